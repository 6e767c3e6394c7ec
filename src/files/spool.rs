//! Time series streamed to disk: each controller's samples go to a spool file
//! in the output's staging folder as they are produced, and are then merged
//! into the CSV row by row, so memory does not grow with the sample count.

use crate::files::destination::{OutputError, StagedDir};
use crate::render::output::{timeseries_values, TimeseriesCsv};
use crate::scenario::Scenario;
use crate::sim::record::MetricsSink;
use crate::sim::runner::{run_counted, ChannelSample, Divergence, Sink, MAX_CHANNELS};
use crate::sim::simulate::{
    channel_names, finished, map_controllers, ControllerResult, Counted, Progress,
};
use std::fmt;
use std::io::{BufReader, BufWriter, Read, Write};

/// Values per channel in a spool record: the reference, then
/// [`timeseries_values`].
const PER_CHANNEL: usize = 9;
/// Size of the buffers between a run and its spool file (bytes).
const BUFFER: usize = 1 << 16;

/// Why a streamed run failed.
#[derive(Debug)]
pub enum StreamError {
    /// A controller's run diverged.
    Diverged(Divergence),
    /// Writing the spool or the CSV failed.
    Output(OutputError),
}

impl fmt::Display for StreamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StreamError::Diverged(d) => d.fmt(f),
            StreamError::Output(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for StreamError {}

impl From<OutputError> for StreamError {
    fn from(e: OutputError) -> Self {
        StreamError::Output(e)
    }
}

/// A sink writing each sample as little-endian `f64`s: `t`, then per channel
/// the reference and [`timeseries_values`]. The first write error is kept
/// and reported after the run.
struct SpoolSink {
    out: BufWriter<std::fs::File>,
    error: Option<std::io::Error>,
}

impl Sink for SpoolSink {
    fn sample(&mut self, t: f64, channels: &[ChannelSample]) {
        if self.error.is_some() {
            return;
        }
        let mut record = [0u8; 8 * (1 + PER_CHANNEL * MAX_CHANNELS)];
        record[..8].copy_from_slice(&t.to_le_bytes());
        let mut at = 8;
        for s in channels.iter().take(MAX_CHANNELS) {
            let values = std::iter::once(s.r).chain(timeseries_values(s));
            for v in values {
                record[at..at + 8].copy_from_slice(&v.to_le_bytes());
                at += 8;
            }
        }
        if let Err(e) = self.out.write_all(&record[..at]) {
            self.error = Some(e);
        }
    }
}

fn spool_name(index: usize) -> String {
    format!(".spool-{index}")
}

/// Runs controller `index` with its metrics computed on the fly and its
/// samples written to its spool file in `dir`.
fn run_spooled(
    scenario: &Scenario,
    index: usize,
    dir: &StagedDir,
    progress: Progress<'_>,
) -> Result<ControllerResult, StreamError> {
    let name = spool_name(index);
    let file = dir.create(&name)?;
    let spool = SpoolSink {
        out: BufWriter::with_capacity(BUFFER, file),
        error: None,
    };
    let mut sink = (MetricsSink::new(scenario, index), spool);
    let work = run_counted(scenario, index, &mut Counted::new(&mut sink, progress))
        .map_err(StreamError::Diverged)?;
    let (metrics, mut spool) = sink;
    let path = dir.path(&name);
    let io = |e| StreamError::Output(OutputError::io(&path, "write the time series")(e));
    if let Some(e) = spool.error.take() {
        return Err(io(e));
    }
    spool.out.flush().map_err(io)?;
    let metrics = metrics.finish(&channel_names(scenario));
    finished(scenario, index, metrics, None, work).map_err(StreamError::Diverged)
}

/// Runs every controller of `scenario` (in parallel when
/// [`crate::sim::simulate::runs_in_parallel`]) and writes the time
/// series to `csv_name` in `dir` (the same bytes as
/// [`crate::render::output::write_timeseries`] of a recorded run), streaming: memory
/// does not depend on the number of samples. The results carry the metrics
/// and no recording. The first divergence in the scenario's order is the
/// error.
pub fn run_all_to_csv(
    scenario: &Scenario,
    dir: &StagedDir,
    csv_name: &str,
    progress: Progress<'_>,
) -> Result<Vec<ControllerResult>, StreamError> {
    let results: Vec<ControllerResult> =
        map_controllers(scenario, |i| run_spooled(scenario, i, dir, progress))
            .into_iter()
            .collect::<Result<_, _>>()?;
    merge(scenario, dir, csv_name, &results)?;
    for i in 0..results.len() {
        let p = dir.path(&spool_name(i));
        std::fs::remove_file(&p).map_err(OutputError::io(&p, "remove"))?;
    }
    Ok(results)
}

/// Reads one record of `channels` channels; `Ok(false)` at the end.
fn read_record(
    r: &mut impl Read,
    channels: usize,
    buf: &mut [u8],
    t: &mut f64,
    values: &mut [f64],
) -> std::io::Result<bool> {
    let len = 8 * (1 + PER_CHANNEL * channels);
    let buf = &mut buf[..len];
    match r.read_exact(buf) {
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(false),
        Err(e) => return Err(e),
        Ok(()) => {}
    }
    let mut words = buf
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])));
    *t = words.next().unwrap_or(f64::NAN);
    for (v, w) in values.iter_mut().zip(words) {
        *v = w;
    }
    Ok(true)
}

/// Merges the controllers' spool files into the CSV, row by row.
fn merge(
    scenario: &Scenario,
    dir: &StagedDir,
    csv_name: &str,
    results: &[ControllerResult],
) -> Result<(), StreamError> {
    let path = dir.path(csv_name);
    let io = |e| StreamError::Output(OutputError::io(&path, "write the time series")(e));
    let channels = scenario.plant.channels().min(MAX_CHANNELS);
    let names: Vec<&str> = results.iter().map(|r| r.name.as_str()).collect();
    let file = dir.create(csv_name)?;
    let mut csv =
        TimeseriesCsv::new(BufWriter::with_capacity(BUFFER, file), scenario, &names).map_err(io)?;
    let mut readers = (0..results.len())
        .map(|i| {
            let p = dir.path(&spool_name(i));
            std::fs::File::open(&p)
                .map(|f| BufReader::with_capacity(BUFFER, f))
                .map_err(|e| StreamError::Output(OutputError::io(&p, "read")(e)))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut buf = [0u8; 8 * (1 + PER_CHANNEL * MAX_CHANNELS)];
    let mut record = [0.0; PER_CHANNEL * MAX_CHANNELS];
    let mut refs = [0.0; MAX_CHANNELS];
    let mut values = vec![[0.0; 8]; results.len() * channels];
    'rows: loop {
        let mut t = 0.0;
        for (c, reader) in readers.iter_mut().enumerate() {
            if !read_record(reader, channels, &mut buf, &mut t, &mut record).map_err(io)? {
                break 'rows;
            }
            for ch in 0..channels {
                let rec = &record[ch * PER_CHANNEL..(ch + 1) * PER_CHANNEL];
                if c == 0 {
                    refs[ch] = rec[0];
                }
                values[c * channels + ch].copy_from_slice(&rec[1..]);
            }
        }
        if readers.is_empty() {
            break;
        }
        csv.row(t, &refs[..channels], &values).map_err(io)?;
    }
    csv.finish().and_then(|mut w| w.flush()).map_err(io)
}
