//! `progress.csv`, one row per evaluation: its columns (the evaluation's, then one per metric of
//! the algorithm, fixed by the registry so that a run's header never changes), its row type, and
//! its writing and reading through the `csv` crate. Files of the layout before one column per
//! metric (a `metrics` column packing `name=value;…`) are read as well.

use anyhow::{anyhow, bail, Context, Result};
use learn::algos::{AlgoId, Metrics};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::path::Path;

/// The name of the progress file in a run folder.
pub const PROGRESS: &str = "progress.csv";

/// The columns of [`Row`], in its order.
const ROW_COLUMNS: [&str; 8] =
    ["step", "wall_s", "episodes", "episode_return", "eval_mean", "eval_std", "eval_sampled_mean", "updates_per_s"];

/// The column of the old layout that packed the metrics.
const PACKED_METRICS: &str = "metrics";

/// A number written with `D` decimals; read back as any number (`NaN` included).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fixed<const D: usize>(pub f64);

impl<const D: usize> Serialize for Fixed<D> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{:.*}", D, self.0))
    }
}

impl<'de, const D: usize> Deserialize<'de> for Fixed<D> {
    fn deserialize<De: Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        f64::deserialize(d).map(Fixed)
    }
}

/// The evaluation columns of a row, which every algorithm's file starts with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Steps done.
    pub step: u64,
    /// Seconds of training so far (resumed runs included).
    pub wall_s: Fixed<1>,
    /// Episodes finished.
    pub episodes: u64,
    /// The return of the last finished episode (NaN before the first ends).
    pub episode_return: Fixed<3>,
    /// Mean of the deterministic policy's evaluation returns.
    pub eval_mean: Fixed<3>,
    /// Their standard deviation.
    pub eval_std: Fixed<3>,
    /// Mean return of the sampled policy, for the algorithms that score it.
    pub eval_sampled_mean: Option<Fixed<3>>,
    /// Gradient updates per second of update time so far in this process.
    pub updates_per_s: Fixed<1>,
}

/// A whole row: the evaluation, then the algorithm's metrics in its columns' order (none where
/// the last update did not report one, as a delayed actor's loss).
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The evaluation columns.
    pub row: Row,
    /// The metric columns.
    pub metrics: Vec<Option<Fixed<6>>>,
}

impl Record {
    /// The record of `algo`'s evaluation `row` after an update that reported `metrics`; a metric
    /// that is not among the algorithm's columns is an error (the registry would be wrong).
    pub fn new(algo: AlgoId, row: Row, metrics: &Metrics) -> Result<Self> {
        let columns = algo.metrics();
        if let Some((name, _)) = metrics.iter().find(|(name, _)| !columns.contains(name)) {
            bail!("{} reported the metric `{name}`, which is not among its progress.csv columns {columns:?}", algo.name());
        }
        let metrics = columns.iter().map(|c| metrics.iter().find(|(name, _)| name == c).map(|(_, v)| Fixed(*v))).collect();
        Ok(Self { row, metrics })
    }

    /// The record as one line of CSV, newline included.
    pub fn to_line(&self) -> Result<Vec<u8>> {
        let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
        w.serialize((&self.row, &self.metrics))?;
        w.into_inner().map_err(|e| anyhow!("{}", e.error()))
    }
}

/// The columns of `algo`'s file.
pub fn header(algo: AlgoId) -> Vec<&'static str> {
    ROW_COLUMNS.iter().chain(algo.metrics()).copied().collect()
}

/// The header line of `algo`'s file, newline included.
pub fn header_line(algo: AlgoId) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    w.write_record(header(algo))?;
    w.into_inner().map_err(|e| anyhow!("{}", e.error()))
}

/// What [`read`] found in a file.
pub struct Progress {
    /// The complete rows, in the file's order.
    pub records: Vec<Record>,
    /// The file ended in a partial row (cut by a kill while it was written), which is left out.
    pub cut: bool,
    /// The file has the layout before one column per metric.
    pub old_layout: bool,
}

/// Reads `algo`'s `progress.csv` at `path` (none when there is no file). A header that is neither
/// the algorithm's nor the old layout's, or a malformed row (but a partial last one), is an error
/// naming the file, the line and what was expected.
pub fn read(path: &Path, algo: AlgoId) -> Result<Option<Progress>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    // Every row is written whole with its newline: what follows the last newline was cut.
    let complete = text.rfind('\n').map_or("", |i| &text[..=i]);
    let cut = complete.len() < text.len();
    let mut reader = csv::ReaderBuilder::new().from_reader(complete.as_bytes());
    let headers = reader.headers().with_context(|| format!("{}: cannot read the header", path.display()))?.clone();
    let expected = header(algo);
    let old: Vec<&str> = ROW_COLUMNS.iter().chain([&PACKED_METRICS]).copied().collect();
    let old_layout = match headers.iter().collect::<Vec<_>>() {
        h if h == expected => false,
        h if h == old => true,
        h if h.is_empty() => return Ok(Some(Progress { records: Vec::new(), cut, old_layout: false })),
        h => bail!(
            "{}: the header is `{}`, expected {}'s `{}` (or `{}`, the layout before one column per metric)",
            path.display(),
            h.join(","),
            algo.name(),
            expected.join(","),
            old.join(",")
        ),
    };
    let mut records = Vec::new();
    for result in reader.records() {
        let line = |e: &dyn std::fmt::Display| anyhow!("{} line {}: {e}", path.display(), records.len() + 2);
        let record = result.map_err(|e| line(&e))?;
        let row: Row = record.deserialize(Some(&headers)).map_err(|e| line(&e))?;
        let cells = record.iter().skip(ROW_COLUMNS.len());
        let metrics =
            if old_layout { unpack_metrics(algo, record.get(ROW_COLUMNS.len()).unwrap_or("")) } else { cells.map(parse_cell).collect() };
        records.push(Record { row, metrics: metrics.map_err(|e| line(&e))? });
    }
    Ok(Some(Progress { records, cut, old_layout }))
}

/// A metric cell: empty, or a number.
fn parse_cell(cell: &str) -> Result<Option<Fixed<6>>> {
    if cell.is_empty() {
        return Ok(None);
    }
    cell.parse().map(|v| Some(Fixed(v))).map_err(|_| anyhow!("`{cell}` is not a number"))
}

/// The old layout's `name=value;…` cell as the metric columns of `algo`.
fn unpack_metrics(algo: AlgoId, packed: &str) -> Result<Vec<Option<Fixed<6>>>> {
    let columns = algo.metrics();
    let mut metrics = vec![None; columns.len()];
    for pair in packed.split(';').filter(|p| !p.is_empty()) {
        let (name, value) = pair.split_once('=').ok_or_else(|| anyhow!("`{pair}` in the metrics column is not name=value"))?;
        let i = columns
            .iter()
            .position(|c| *c == name)
            .ok_or_else(|| anyhow!("`{name}` is not a metric of {} (its metrics: {})", algo.name(), columns.join(", ")))?;
        metrics[i] = parse_cell(value)?;
    }
    Ok(metrics)
}

/// Keeps the header and the rows of `algo`'s `progress.csv` at `path` up to the checkpoint at
/// `step` (a killed run may have evaluated past its last checkpoint; the resumed run writes those
/// rows again), and drops a partial last row that a kill in the middle of a write may leave. A
/// file of the old layout is rewritten in the current one. A malformed row before the end is an
/// error naming its line: nothing is silently dropped from the middle of the file.
pub fn truncate(path: &Path, algo: AlgoId, step: u64) -> Result<()> {
    let Some(progress) = read(path, algo)? else { return Ok(()) };
    if progress.old_layout {
        eprintln!("note: {} has the layout before one column per metric; it is rewritten with one column per metric", path.display());
    }
    let mut text = header_line(algo)?;
    for record in progress.records.iter().filter(|r| r.row.step <= step) {
        text.extend(record.to_line()?);
    }
    learn::tensor_io::write_atomically(path, &text)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(step: u64) -> Row {
        Row {
            step,
            wall_s: Fixed(12.34),
            episodes: 7,
            episode_return: Fixed(f64::NAN),
            eval_mean: Fixed(-1.23456),
            eval_std: Fixed(0.5),
            eval_sampled_mean: None,
            updates_per_s: Fixed(99.95),
        }
    }

    #[test]
    fn the_row_type_names_the_columns_it_writes() {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(row(1)).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().next().unwrap(), ROW_COLUMNS.join(","));
    }

    #[test]
    fn a_row_has_one_column_per_metric_of_the_algorithm_with_fixed_decimals() {
        let record = Record::new(AlgoId::Td3, row(250), &vec![("critic_loss", 0.1234567)]).unwrap();
        assert_eq!(String::from_utf8(record.to_line().unwrap()).unwrap(), "250,12.3,7,NaN,-1.235,0.500,,100.0,0.123457,\n");
        assert_eq!(
            String::from_utf8(header_line(AlgoId::Td3).unwrap()).unwrap(),
            "step,wall_s,episodes,episode_return,eval_mean,eval_std,eval_sampled_mean,updates_per_s,critic_loss,actor_loss\n"
        );
        let err = Record::new(AlgoId::Td3, row(250), &vec![("qd_loss", 1.0)]).unwrap_err().to_string();
        assert!(err.contains("qd_loss") && err.contains("critic_loss"), "{err}");
    }

    #[test]
    fn files_of_the_old_layout_are_read_and_a_foreign_header_is_refused() {
        let dir = std::env::temp_dir().join(format!("d2pc-progress-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(PROGRESS);
        let old = "step,wall_s,episodes,episode_return,eval_mean,eval_std,eval_sampled_mean,updates_per_s,metrics\n\
                   250,0.1,3,NaN,10.000,1.000,,0.0,\n\
                   500,2.0,9,12.500,20.000,2.000,,50.0,critic_loss=0.500000;actor_loss=-1.000000\n";
        std::fs::write(&path, old).unwrap();
        let p = read(&path, AlgoId::Td3).unwrap().unwrap();
        assert!(p.old_layout && !p.cut);
        assert_eq!(p.records.len(), 2);
        assert_eq!(p.records[1].metrics, vec![Some(Fixed(0.5)), Some(Fixed(-1.0))]);
        truncate(&path, AlgoId::Td3, 1000).unwrap();
        let new = std::fs::read_to_string(&path).unwrap();
        assert_eq!(new.lines().nth(2).unwrap(), "500,2.0,9,12.500,20.000,2.000,,50.0,0.500000,-1.000000");
        let lines = |records: &[Record]| records.iter().map(|r| r.to_line().unwrap()).collect::<Vec<_>>();
        assert_eq!(lines(&read(&path, AlgoId::Td3).unwrap().unwrap().records), lines(&p.records), "the rewrite keeps every figure");
        // A metric the algorithm does not have, and a header of another algorithm, are named.
        std::fs::write(&path, old.replace("actor_loss=", "qd_loss=")).unwrap();
        let err = format!("{:#}", read(&path, AlgoId::Td3).err().unwrap());
        assert!(err.contains("line 3") && err.contains("`qd_loss` is not a metric of td3"), "{err}");
        std::fs::write(&path, String::from_utf8(header_line(AlgoId::Sac).unwrap()).unwrap()).unwrap();
        let err = format!("{:#}", read(&path, AlgoId::Td3).err().unwrap());
        assert!(err.contains("expected td3's `step,") && err.contains("alpha_loss"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
