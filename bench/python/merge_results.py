"""Merge per-case sweep results into one document (bench/compare.sh runs each
case of each side in turn, interleaving the sides).

    python merge_results.py cases OUT IN...   scipy or alternatives documents:
                                              "meta" from the first, every case key
                                              from each (a case in two inputs is an
                                              error); meta.total_sweep_s summed
    python merge_results.py runs OUT IN...    esosmc documents (examples/work_precision.rs):
                                              "meta" from the first, "runs" concatenated
"""

import json
import sys


def main(argv):
    kind, out_path, inputs = argv[1], argv[2], argv[3:]
    if kind not in ("cases", "runs") or not inputs:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    docs = []
    for path in inputs:
        with open(path) as f:
            docs.append(json.load(f))
    merged = dict(meta=dict(docs[0]["meta"]))
    if kind == "runs":
        merged["runs"] = [r for d in docs for r in d["runs"]]
    else:
        merged["meta"]["total_sweep_s"] = sum(d["meta"].get("total_sweep_s", 0.0) for d in docs)
        for path, d in zip(inputs, docs):
            for key, value in d.items():
                if key == "meta":
                    continue
                if key in merged:
                    print(f"{path}: case {key} is in two inputs", file=sys.stderr)
                    sys.exit(1)
                merged[key] = value
    with open(out_path, "w") as f:
        json.dump(merged, f, indent=1)


if __name__ == "__main__":
    main(sys.argv)
