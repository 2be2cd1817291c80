//! `d2pc plot`: evaluation return against steps, one line per algorithm (mean over seeds with a
//! band of ± 1 sample standard deviation, the convention the table uses too, named in the figure),
//! one panel per task, the legend beside the panels; written as SVG and PNG. Runs of different
//! lengths (a killed or running run beside finished ones) are drawn over the steps they cover,
//! with a warning for each run that is incomplete.

use anyhow::{bail, Result};
use clap::Args;
use learn::algos::AlgoId;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Options of `d2pc plot`.
#[derive(Args)]
pub struct PlotArgs {
    /// Run folders (or folders holding run folders, such as `runs/`).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Output file; the SVG and a PNG beside it are written.
    #[arg(short, long, default_value = "curves.svg")]
    pub output: PathBuf,
    /// Also print a Markdown table on standard output: per task and algorithm, the final
    /// evaluation (mean ± sample standard deviation over seeds, and per seed) and each seed's best.
    #[arg(long)]
    pub table: bool,
    /// With --table: a column with the step at which each seed's evaluation first reached this
    /// return (`–` where it never did).
    #[arg(long, requires = "table", allow_negative_numbers = true)]
    pub threshold: Option<f64>,
}

/// One run's evaluation curve.
struct Curve {
    env: String,
    algo: AlgoId,
    seed: u64,
    points: Vec<(u64, f64)>,
}

/// Reads a run's curve; warns when the run is incomplete (killed, or still running).
fn read_curve(dir: &Path) -> Result<Curve> {
    let cfg = crate::run_dir::config(dir)?;
    let algo = cfg.agent.algo();
    let path = dir.join(crate::progress_file::PROGRESS);
    let progress = crate::progress_file::read(&path, algo)?;
    if progress.as_ref().is_some_and(|p| p.cut) {
        eprintln!("warning: {}: the last line is incomplete (the run was stopped while writing it); it is left out", path.display());
    }
    let points: Vec<(u64, f64)> = progress.map_or(Vec::new(), |p| p.records.iter().map(|r| (r.row.step, r.row.eval_mean.0)).collect());
    match points.last() {
        None => eprintln!(
            "warning: {} has no evaluation yet (of {} steps); it is left out of the curves and the table",
            dir.display(),
            cfg.steps
        ),
        Some(&(s, _)) if s < cfg.steps => {
            eprintln!("warning: {} is incomplete: evaluated to step {s} of {}; its curve ends there", dir.display(), cfg.steps)
        }
        Some(_) => {}
    }
    Ok(Curve { env: cfg.env.0.name(), algo, seed: cfg.seed, points })
}

fn collect_runs(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.join("config.toml").exists() {
            out.push(p.clone());
        } else if p.is_dir() {
            let mut children: Vec<PathBuf> =
                std::fs::read_dir(p)?.filter_map(|e| e.ok().map(|e| e.path())).filter(|c| c.join("config.toml").exists()).collect();
            children.sort();
            out.extend(children);
        } else {
            bail!("{} is not a run folder (no config.toml) nor a folder of runs", p.display());
        }
    }
    if out.is_empty() {
        bail!("no run folders found in {paths:?}");
    }
    Ok(out)
}

/// An evaluated step, the mean over the runs that reached it and their sample standard deviation
/// (none for a single run).
type Point = (f64, f64, Option<f64>);

/// The [`Point`] of each evaluated step of `curves`.
fn aggregate(curves: &[&Curve]) -> Vec<Point> {
    let mut at: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
    for (s, v) in curves.iter().flat_map(|c| &c.points) {
        at.entry(*s).or_default().push(*v);
    }
    at.into_iter().map(|(s, values)| (s as f64, crate::stats::mean(&values), crate::stats::sample_std(&values))).collect()
}

/// Runs `d2pc plot`.
pub fn run(args: PlotArgs) -> Result<()> {
    let runs = collect_runs(&args.runs)?;
    let curves: Vec<Curve> =
        runs.iter().map(|r| read_curve(r)).filter(|c| c.as_ref().map_or(true, |c| !c.points.is_empty())).collect::<Result<_>>()?;
    if curves.is_empty() {
        bail!("none of the {} runs has an evaluation yet", runs.len());
    }
    let mut groups = Groups::new();
    for c in &curves {
        groups.entry(&c.env).or_default().entry(c.algo.name()).or_default().push(c);
    }
    plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("../../assets/DejaVuSans.ttf"))
        .map_err(|_| anyhow::anyhow!("cannot load the embedded font"))?;
    let svg = args.output.with_extension("svg");
    let png = args.output.with_extension("png");
    let size = figure_size(groups.len());
    draw(SVGBackend::new(&svg, size).into_drawing_area(), &groups)?;
    draw(BitMapBackend::new(&png, size).into_drawing_area(), &groups)?;
    eprintln!("wrote {} and {} ({} runs)", svg.display(), png.display(), curves.len());
    if args.table {
        print!("{}", table(&groups, args.threshold));
    }
    Ok(())
}

/// The Markdown summary of `d2pc plot --table`: one row per task and algorithm, runs in the
/// order of their run folders; "seeds" counts distinct seeds (a seed run twice counts once, with
/// a warning); "final" is each run's last evaluation.
fn table(groups: &Groups, threshold: Option<f64>) -> String {
    let list = |v: Vec<String>| v.join(", ");
    let first_col = threshold.map(|t| format!(" first evaluation ≥ {t} (per seed) |")).unwrap_or_default();
    let mut out = format!("| task | algorithm | seeds |{first_col} final step (per seed) | final evaluation (mean ± sample std over seeds) | final, per seed | best, per seed |\n");
    out += &format!("| --- | --- | ---: |{} --- | ---: | --- | --- |\n", if threshold.is_some() { " --- |" } else { "" });
    for (task, algos) in groups {
        for (algo, curves) in algos {
            let seeds: std::collections::BTreeSet<u64> = curves.iter().map(|c| c.seed).collect();
            if seeds.len() < curves.len() {
                eprintln!("warning: {task} {algo}: {} runs of {} seeds (some seed has more than one run)", curves.len(), seeds.len());
            }
            let last: Vec<(u64, f64)> = curves.iter().filter_map(|c| c.points.last().copied()).collect();
            let finals: Vec<f64> = last.iter().map(|p| p.1).collect();
            let mean = crate::stats::mean(&finals);
            let sd = crate::stats::sample_std(&finals).map_or("–".to_string(), |sd| format!("{sd:.1}"));
            let first = threshold.map(|t| {
                let steps = curves.iter().map(|c| c.points.iter().find(|p| p.1 >= t).map_or("–".to_string(), |p| p.0.to_string()));
                format!(" {} |", list(steps.collect()))
            });
            let best = curves.iter().map(|c| format!("{:.1}", c.points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max)));
            out += &format!(
                "| {task} | {algo} | {} |{} {} | {mean:.1} ± {sd} | {} | {} |\n",
                seeds.len(),
                first.unwrap_or_default(),
                list(last.iter().map(|p| p.0.to_string()).collect()),
                list(finals.iter().map(|v| format!("{v:.1}")).collect()),
                list(best.collect()),
            );
        }
    }
    out
}

/// Runs by task, then by algorithm name.
type Groups<'a> = BTreeMap<&'a str, BTreeMap<&'static str, Vec<&'a Curve>>>;

/// One panel's size in pixels; the panels sit three to a row.
const PANEL: (u32, u32) = (720, 500);
/// The width of the legend beside the panels.
const LEGEND_WIDTH: u32 = 340;
/// Text sizes in pixels: panel titles, axis descriptions, tick labels, the legend and the note.
const TITLE_SIZE: u32 = 32;
const AXIS_SIZE: u32 = 26;
const TICK_SIZE: u32 = 22;
const LEGEND_SIZE: u32 = 26;
const NOTE_SIZE: u32 = 22;
/// The note's margins and line height.
const NOTE_MARGIN: u32 = 24;
const NOTE_LINE: u32 = NOTE_SIZE * 3 / 2;
/// How the curves summarise the seeds: written under the panels.
const CONVENTION: &str =
    "Line: mean over seeds. Band: mean ± 1 sample standard deviation (n − 1) over seeds; none where a step has one seed.";
/// A colour per algorithm, in the registry's order (Tableau 10: distinct on white, none pale).
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn font(size: u32) -> FontDesc<'static> {
    ("sans-serif", size).into_font()
}

/// The note on the bands in lines that fit a figure `width` pixels wide.
fn note_lines(width: u32) -> Vec<String> {
    let fits = |line: &str| font(NOTE_SIZE).box_size(line).is_ok_and(|(w, _)| w + 2 * NOTE_MARGIN <= width);
    let mut lines: Vec<String> = Vec::new();
    for word in CONVENTION.split(' ') {
        match lines.last_mut() {
            Some(line) if fits(&format!("{line} {word}")) => *line = format!("{line} {word}"),
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// The height of the note under the panels of a figure `width` pixels wide.
fn note_height(width: u32) -> u32 {
    note_lines(width).len() as u32 * NOTE_LINE + NOTE_MARGIN
}

/// The figure's size for `tasks` panels: the panels, the legend beside them and the note below.
fn figure_size(tasks: usize) -> (u32, u32) {
    let (cols, rows) = (tasks.min(3) as u32, tasks.div_ceil(3) as u32);
    let width = cols * PANEL.0 + LEGEND_WIDTH;
    (width, rows * PANEL.1 + note_height(width))
}

/// The same colour for an algorithm in every panel and every figure.
fn colour(algo: AlgoId) -> RGBColor {
    COLOURS[AlgoId::ALL.iter().position(|a| *a == algo).unwrap_or(0) % COLOURS.len()]
}

fn draw_error<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("cannot draw the figure: {e}")
}

/// Draws the panels (one per task, the data only), the legend beside them and the note on the
/// seeds' summary below them.
fn draw<DB: DrawingBackend>(root: DrawingArea<DB, plotters::coord::Shift>, groups: &Groups) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(draw_error)?;
    let (width, height) = root.dim_in_pixel();
    let (upper, note) = root.split_vertically(height - note_height(width));
    let (plots, legend) = upper.split_horizontally(width - LEGEND_WIDTH);
    let panels = plots.split_evenly((groups.len().div_ceil(3), groups.len().min(3)));
    let left_centred = |size: u32| font(size).into_text_style(&root).pos(Pos::new(HPos::Left, VPos::Center));
    for (panel, (task, algos)) in panels.iter().zip(groups) {
        let series: Vec<(AlgoId, Vec<Point>)> = algos.values().map(|c| (c[0].algo, aggregate(c))).collect();
        let points = || series.iter().flat_map(|(_, s)| s.iter());
        let xmax = points().map(|p| p.0).fold(1.0, f64::max);
        let ends = points().flat_map(|p| [p.1 - p.2.unwrap_or(0.0), p.1 + p.2.unwrap_or(0.0)]);
        let (ymin, ymax) = ends.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let (ymin, ymax) = match (ymin, ymax) {
            (lo, hi) if lo.is_finite() && hi > lo => (lo, hi),
            (flat, _) if flat.is_finite() => (flat - 1.0, flat + 1.0),
            _ => (0.0, 1.0),
        };
        let pad = 0.05 * (ymax - ymin); // the curves clear the axes
        let (ymin, ymax) = (ymin - pad, ymax + pad);
        let mut chart = ChartBuilder::on(panel)
            .caption(*task, font(TITLE_SIZE))
            .margin(16)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..xmax, ymin..ymax)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_labels(6)
            .y_labels(6)
            .max_light_lines(0)
            .bold_line_style(BLACK.mix(0.12))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(AXIS_SIZE))
            .x_desc("environment steps")
            .y_desc("evaluation return")
            .x_label_formatter(&|x| step_label(*x))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()
            .map_err(draw_error)?;
        for (algo, s) in &series {
            let c = colour(*algo);
            let sd = |p: &Point| p.2.unwrap_or(0.0);
            let band: Vec<(f64, f64)> = s.iter().map(|p| (p.0, p.1 + sd(p))).chain(s.iter().rev().map(|p| (p.0, p.1 - sd(p)))).collect();
            chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.18)))).map_err(draw_error)?;
            chart.draw_series(LineSeries::new(s.iter().map(|p| (p.0, p.1)), c.stroke_width(3))).map_err(draw_error)?;
        }
    }
    // The legend: every algorithm of the figure, with its seeds (the fewest and most of a task).
    let mut seeds: BTreeMap<&str, (AlgoId, usize, usize)> = BTreeMap::new();
    for (algo, curves) in groups.values().flatten() {
        let n = curves.iter().map(|c| c.seed).collect::<std::collections::BTreeSet<_>>().len();
        let e = seeds.entry(algo).or_insert((curves[0].algo, n, n));
        (e.1, e.2) = (e.1.min(n), e.2.max(n));
    }
    let entry_height = (LEGEND_SIZE * 7 / 4) as i32;
    for (i, (name, (algo, fewest, most))) in seeds.iter().enumerate() {
        let y = 60 + i as i32 * entry_height;
        let count = if fewest == most { format!("{most}") } else { format!("{fewest}–{most}") };
        let label = format!("{name}  ({count} seed{})", if *most == 1 { "" } else { "s" });
        legend.draw(&PathElement::new(vec![(12, y), (56, y)], colour(*algo).stroke_width(4))).map_err(draw_error)?;
        legend.draw(&Text::new(label, (68, y), left_centred(LEGEND_SIZE))).map_err(draw_error)?;
    }
    for (i, line) in note_lines(width).into_iter().enumerate() {
        let y = (i as u32 * NOTE_LINE + NOTE_LINE / 2) as i32;
        note.draw(&Text::new(line, (NOTE_MARGIN as i32, y), left_centred(NOTE_SIZE))).map_err(draw_error)?;
    }
    root.present().map_err(draw_error)?;
    Ok(())
}

/// A step count as a short axis label: `50k`, `1.5M`, `500`.
fn step_label(x: f64) -> String {
    if x.abs() >= 1e6 {
        format!("{}M", x / 1e6)
    } else if x.abs() >= 1e3 {
        format!("{}k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_are_the_sample_standard_deviation_over_the_runs_that_reached_a_step() {
        let curve = |seed, points: Vec<(u64, f64)>| Curve { env: "hopper".into(), algo: AlgoId::Td3, seed, points };
        let (a, b) = (curve(0, vec![(100, 1.0), (200, 5.0)]), curve(1, vec![(100, 3.0)]));
        let at = aggregate(&[&a, &b]);
        assert_eq!(at[0].0, 100.0);
        assert_eq!(at[0].1, 2.0);
        assert!((at[0].2.unwrap() - 2f64.sqrt()).abs() < 1e-12, "the sample deviation of 1 and 3 is √2 (not 1): {at:?}");
        assert_eq!((at[1].1, at[1].2), (5.0, None), "one run: no band");
    }
}
