//! `d2pc plot`: evaluation return against steps, one line per algorithm (mean over seeds with a
//! ±1 standard deviation band), one panel per task; written as SVG and PNG. Runs of different
//! lengths (a killed or running run beside finished ones) are drawn over the steps they cover,
//! with a warning for each run that is incomplete.

use anyhow::{bail, Context, Result};
use clap::Args;
use plotters::prelude::*;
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
    algo: String,
    seed: u64,
    points: Vec<(u64, f64)>,
}

/// Reads a run's curve; warns when the run is incomplete (killed, or still running).
fn read_curve(dir: &Path) -> Result<Curve> {
    let cfg = crate::run_dir::config(dir)?;
    let path = dir.join(crate::trainer::PROGRESS);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let mut points = Vec::new();
    let mut lines = text.split_inclusive('\n').enumerate();
    if let Some((_, header)) = lines.next() {
        let header: Vec<&str> = header.trim_end().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).with_context(|| format!("{}: no `{name}` column", path.display()));
        let (step, eval) = (col("step")?, col("eval_mean")?);
        for (i, line) in lines {
            let Some(row) = line.strip_suffix('\n') else {
                eprintln!("warning: {}: the last line is incomplete (the run was stopped while writing it); it is left out", path.display());
                break;
            };
            let c: Vec<&str> = row.split(',').collect();
            let (Some(s), Some(e)) = (c.get(step).and_then(|v| v.parse().ok()), c.get(eval).and_then(|v| v.parse().ok())) else {
                bail!("{} line {}: malformed row `{row}`", path.display(), i + 1);
            };
            points.push((s, e));
        }
    }
    match points.last() {
        None => eprintln!("warning: {} has no evaluation yet (of {} steps); it is left out of the curves and the table", dir.display(), cfg.steps),
        Some(&(s, _)) if s < cfg.steps => eprintln!("warning: {} is incomplete: evaluated to step {s} of {}; its curve ends there", dir.display(), cfg.steps),
        Some(_) => {}
    }
    Ok(Curve { env: cfg.env, algo: cfg.agent.algo().name().to_string(), seed: cfg.seed, points })
}

fn collect_runs(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.join("config.toml").exists() {
            out.push(p.clone());
        } else if p.is_dir() {
            let mut children: Vec<PathBuf> = std::fs::read_dir(p)?.filter_map(|e| e.ok().map(|e| e.path())).filter(|c| c.join("config.toml").exists()).collect();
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

/// Mean and standard deviation at each evaluated step, over the runs that reached it.
fn aggregate(curves: &[&Curve]) -> Vec<(f64, f64, f64)> {
    let mut at: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
    for (s, v) in curves.iter().flat_map(|c| &c.points) {
        at.entry(*s).or_default().push(*v);
    }
    at.into_iter()
        .map(|(s, values)| {
            let (mean, sd) = crate::stats::mean_and_std(&values);
            (s as f64, mean, sd)
        })
        .collect()
}

/// Runs `d2pc plot`.
pub fn run(args: PlotArgs) -> Result<()> {
    let runs = collect_runs(&args.runs)?;
    let curves: Vec<Curve> = runs.iter().map(|r| read_curve(r)).filter(|c| c.as_ref().map_or(true, |c| !c.points.is_empty())).collect::<Result<_>>()?;
    if curves.is_empty() {
        bail!("none of the {} runs has an evaluation yet", runs.len());
    }
    // task -> algo -> seeds
    let mut groups: BTreeMap<&str, BTreeMap<&str, Vec<&Curve>>> = BTreeMap::new();
    for c in &curves {
        groups.entry(&c.env).or_default().entry(&c.algo).or_default().push(c);
    }
    plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("../../assets/DejaVuSans.ttf"))
        .map_err(|_| anyhow::anyhow!("cannot load the embedded font"))?;
    let svg = args.output.with_extension("svg");
    let png = args.output.with_extension("png");
    let (w, h) = (520 * groups.len().min(3) as u32, 380 * groups.len().div_ceil(3) as u32);
    draw(SVGBackend::new(&svg, (w, h)).into_drawing_area(), &groups)?;
    draw(BitMapBackend::new(&png, (w, h)).into_drawing_area(), &groups)?;
    eprintln!("wrote {} and {} ({} runs)", svg.display(), png.display(), curves.len());
    if args.table {
        print!("{}", table(&groups, args.threshold));
    }
    Ok(())
}

/// The Markdown summary of `d2pc plot --table`: one row per task and algorithm, runs in the
/// order of their run folders; "seeds" counts distinct seeds (a seed run twice counts once, with
/// a warning); "final" is each run's last evaluation.
fn table(groups: &BTreeMap<&str, BTreeMap<&str, Vec<&Curve>>>, threshold: Option<f64>) -> String {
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
            let mean = finals.iter().sum::<f64>() / finals.len().max(1) as f64;
            // The sample standard deviation (n − 1): a spread over a handful of seeds.
            let sd = match finals.len() {
                0 | 1 => "–".to_string(),
                n => format!("{:.1}", (finals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()),
            };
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

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, plotters::coord::Shift>, groups: &BTreeMap<&str, BTreeMap<&str, Vec<&Curve>>>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let cols = groups.len().min(3);
    let panels = root.split_evenly((groups.len().div_ceil(3), cols));
    for (panel, (task, algos)) in panels.iter().zip(groups) {
        let series: Vec<(&str, Vec<(f64, f64, f64)>)> = algos.iter().map(|(a, c)| (*a, aggregate(c))).collect();
        let xmax = series.iter().flat_map(|(_, s)| s.iter().map(|p| p.0)).fold(1.0, f64::max);
        let (ymin, ymax) = series.iter().flat_map(|(_, s)| s.iter().flat_map(|p| [p.1 - p.2, p.1 + p.2])).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let (ymin, ymax) = if ymin.is_finite() && ymax > ymin { (ymin, ymax) } else { (0.0, 1.0) };
        let mut chart = ChartBuilder::on(panel)
            .caption(*task, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..xmax, ymin..ymax)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("environment steps")
            .y_desc("evaluation return")
            .x_label_formatter(&|x| step_label(*x))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        for (algo, s) in &series {
            // The same colour for an algorithm in every panel.
            let i = learn::algos::AlgoId::parse(algo).map_or(0, |a| learn::algos::AlgoId::ALL.iter().position(|b| *b == a).unwrap_or(0));
            let color = Palette99::pick(i).to_rgba();
            let band: Vec<(f64, f64)> = s.iter().map(|p| (p.0, p.1 + p.2)).chain(s.iter().rev().map(|p| (p.0, p.1 - p.2))).collect();
            chart.draw_series(std::iter::once(Polygon::new(band, color.mix(0.2)))).map_err(|e| anyhow::anyhow!("{e}"))?;
            chart
                .draw_series(LineSeries::new(s.iter().map(|p| (p.0, p.1)), color.stroke_width(2)))
                .map_err(|e| anyhow::anyhow!("{e}"))?
                .label(*algo)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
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
