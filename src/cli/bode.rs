//! `esosmc bode`.

use super::common::{emit, input_error, output_error, run_error, stage, Failure};
use esosmc::scenario::Scenario;
use std::path::PathBuf;

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct BodeArgs {
    /// The scenario file (TOML).
    pub file: PathBuf,
    /// Angular frequencies in rad/s, comma-separated (default: 200 points,
    /// 0.01 to 1000, logarithmic).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub omega: Option<Vec<f64>>,
    /// Linearise at these positions, one per channel, velocity zero
    /// (default: the scenario's initial positions).
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub at: Option<Vec<f64>>,
    /// Print the analysis document (JSON).
    #[arg(long)]
    pub json: bool,
    /// Write DIR/bode.json, DIR/bode.csv, DIR/margins.csv and one Bode
    /// figure per controller and channel,
    /// DIR/bode_<controller>_<channel>.png and .svg (the folder is
    /// replaced as a whole).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// `esosmc bode FILE`: the frequency analysis of every controller, as text
/// or JSON, and with `--out` its documents and figures.
pub(crate) fn bode(args: BodeArgs) -> Result<(), Failure> {
    let BodeArgs {
        file,
        omega,
        at,
        json,
        out,
    } = args;
    let scenario = Scenario::from_file(&file).map_err(input_error)?;
    let omega = match omega {
        Some(list) => {
            esosmc::studies::bode::check_omega(&list)
                .map_err(|e| input_error(format!("--omega: {e}")))?;
            list
        }
        None => esosmc::studies::bode::default_omega(),
    };
    let staged = stage(out.as_deref())?;
    let doc = esosmc::studies::bode::analyse(&scenario, &omega, at.as_deref()).map_err(|e| {
        let source = if at.is_some() {
            "--at".to_string()
        } else {
            file.display().to_string()
        };
        input_error(format!("{source}: {e}"))
    })?;
    esosmc::studies::bode::check_finite(&doc).map_err(run_error)?;
    let text = serde_json::to_string_pretty(&doc).map_err(run_error)?;
    if let Some(staged) = staged {
        staged
            .write("bode.json", format!("{text}\n").as_bytes())
            .map_err(output_error)?;
        staged
            .write("bode.csv", esosmc::studies::bode::to_csv(&doc).as_bytes())
            .map_err(output_error)?;
        staged
            .write(
                "margins.csv",
                esosmc::studies::bode::margins_csv(&doc).as_bytes(),
            )
            .map_err(output_error)?;
        for f in esosmc::studies::bode::figures(&doc) {
            f.write_png(&staged.path(&format!("{}.png", f.name)))
                .map_err(run_error)?;
            staged
                .write(
                    &format!("{}.svg", f.name),
                    f.to_svg().map_err(run_error)?.as_bytes(),
                )
                .map_err(output_error)?;
        }
        staged.commit().map_err(output_error)?;
    }
    if json {
        emit(&format!("{text}\n"))?;
    } else {
        emit(&esosmc::studies::bode::to_text(&doc))?;
    }
    Ok(())
}
