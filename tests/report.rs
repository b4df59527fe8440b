//! Convergence report and plot: JSON/CSV round trips, log schedule, SVG and PNG plots. No device
//! needed.

mod common;

use std::fs;

use common::TempDir;

use sppm::output::{
    plot_reports, ActualError, ErrorSummary, LogSchedule, Operation, OutputError, PlotMetric,
    Report, ReportSample, CSV_COLUMNS, PLOT_SIZE,
};

/// Error falling as `1/sqrt(t)` (estimated a little above actual), logged at 0.1 s * 1.25^k.
fn converging_report(label: &str, scale: f64) -> Report {
    let mut samples = Vec::new();
    for k in 0..30 {
        let seconds = 0.1 * 1.25f64.powi(k);
        let error = scale / seconds.sqrt();
        samples.push(ReportSample {
            seconds,
            iteration: 4 * k as u32 + 1,
            photons: 1_000_000 * (4 * k as u64 + 1),
            image_mean: Some(0.5),
            estimated_error: Some(ErrorSummary {
                mean: 1.5 * error,
                p50: error,
                p90: 2.0 * error,
                p99: 4.0 * error,
                bounded_fraction: (f64::from(k as u8) / 30.0),
            }),
            actual: Some(ActualError {
                rmse: error,
                rel_rmse: 2.0 * error,
                rel_mse: error * error,
                mean_abs_error: 0.8 * error,
            }),
        });
    }
    Report {
        label: label.to_string(),
        scene: "cornell".to_string(),
        device: "lavapipe".to_string(),
        settings: vec![
            ("photons_per_iteration".to_string(), "1000000".to_string()),
            ("alpha".to_string(), "0.7".to_string()),
        ],
        samples,
    }
}

/// Samples with some values missing: the first has neither error, the second only the estimate.
fn sparse_report() -> Report {
    Report {
        label: "sparse, \"quoted\" <label>".to_string(),
        scene: "box".to_string(),
        device: "cpu".to_string(),
        settings: vec![],
        samples: vec![
            ReportSample {
                seconds: 0.1,
                iteration: 1,
                photons: 100,
                image_mean: None,
                estimated_error: None,
                actual: None,
            },
            ReportSample {
                seconds: 0.125,
                iteration: 2,
                photons: 200,
                image_mean: Some(0.25),
                estimated_error: Some(ErrorSummary {
                    mean: 0.5,
                    p50: 0.25,
                    p90: 1.0,
                    p99: 2.0,
                    bounded_fraction: 0.0,
                }),
                actual: None,
            },
            ReportSample {
                seconds: 3.0,
                iteration: 30,
                photons: 3000,
                image_mean: Some(0.25),
                estimated_error: None,
                actual: Some(ActualError {
                    rmse: 1e-7,
                    rel_rmse: 4e-7,
                    rel_mse: 1.5e-13,
                    mean_abs_error: 5e-8,
                }),
            },
        ],
    }
}

fn invalid_message(
    result: Result<impl std::fmt::Debug, OutputError>,
    operation: Operation,
) -> String {
    match result {
        Err(OutputError::Invalid {
            operation: op,
            path: _,
            message,
        }) => {
            assert_eq!(op, operation);
            message
        }
        other => panic!("expected an Invalid error, got {other:?}"),
    }
}

#[test]
fn json_round_trip() {
    let dir = TempDir::new("json");
    for report in [converging_report("SPPM", 0.1), sparse_report()] {
        let path = dir.path("run.json");
        report.write_json(&path).unwrap();
        assert_eq!(Report::read_json(&path).unwrap(), report);
        // `write` picks JSON by the extension, in any case.
        let upper = dir.path("RUN.JSON");
        report.write(&upper).unwrap();
        assert_eq!(Report::read_json(&upper).unwrap(), report);
    }
    // No temporary file is left behind.
    assert_eq!(dir.entries(), ["RUN.JSON", "run.json"]);

    let text = fs::read_to_string(dir.path("run.json")).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["format"], "sppm-report");
    assert_eq!(value["version"], 1);
    assert_eq!(value["samples"][0]["actual"], serde_json::Value::Null);
}

#[test]
fn read_json_errors_name_the_file() {
    let dir = TempDir::new("read-errors");
    let missing = dir.path("missing.json");
    let error = Report::read_json(&missing).unwrap_err();
    assert!(matches!(error, OutputError::Io { .. }), "{error:?}");
    assert!(error.to_string().starts_with("reading report "), "{error}");
    assert!(error.to_string().contains("missing.json"), "{error}");

    let not_json = dir.path("not.json");
    fs::write(&not_json, "seconds,iteration\n").unwrap();
    let error = Report::read_json(&not_json).unwrap_err();
    assert!(matches!(error, OutputError::Json { .. }), "{error:?}");
    assert!(error.to_string().contains("not.json"), "{error}");

    let other = dir.path("other.json");
    fs::write(&other, r#"{"label": "x"}"#).unwrap();
    let message = invalid_message(Report::read_json(&other), Operation::ReadReport);
    assert!(message.contains("not an sppm report"), "{message}");

    let future = dir.path("future.json");
    fs::write(&future, r#"{"format": "sppm-report", "version": 7}"#).unwrap();
    let message = invalid_message(Report::read_json(&future), Operation::ReadReport);
    assert!(message.contains("version 7"), "{message}");

    // A fraction outside [0, 1] is refused on reading as on writing.
    let mut report = sparse_report();
    report.write_json(&dir.path("bad.json")).unwrap();
    let text = fs::read_to_string(dir.path("bad.json"))
        .unwrap()
        .replace("\"bounded_fraction\": 0.0", "\"bounded_fraction\": 1.5");
    fs::write(dir.path("bad.json"), text).unwrap();
    let message = invalid_message(
        Report::read_json(&dir.path("bad.json")),
        Operation::ReadReport,
    );
    assert!(
        message.contains("sample 1") && message.contains("bounded_fraction"),
        "{message}"
    );
    report.samples.clear();
    report.write_json(&dir.path("empty.json")).unwrap();
    assert_eq!(Report::read_json(&dir.path("empty.json")).unwrap(), report);
}

#[test]
fn csv_header_and_rows() {
    let dir = TempDir::new("csv");
    let path = dir.path("run.csv");
    sparse_report().write(&path).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines,
        [
            "seconds,iteration,photons,image_mean,estimated_mean,estimated_p50,estimated_p90,\
             estimated_p99,estimated_bounded_fraction,rmse,rel_rmse,rel_mse,mean_abs_error",
            "0.1,1,100,,,,,,,,,,",
            "0.125,2,200,0.25,0.5,0.25,1.0,2.0,0.0,,,,",
            "3.0,30,3000,0.25,,,,,,1e-7,4e-7,1.5e-13,5e-8",
        ]
    );
    assert_eq!(lines[0], CSV_COLUMNS.join(","));
    assert!(text.ends_with('\n'));

    // Every cell of a full report reads back as the value written.
    let report = converging_report("SPPM", 0.1);
    report.write_csv(&path).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), report.samples.len());
    for (row, sample) in rows.iter().zip(&report.samples) {
        assert_eq!(row.len(), CSV_COLUMNS.len());
        assert_eq!(row[0].parse::<f64>().unwrap(), sample.seconds);
        assert_eq!(row[1].parse::<u32>().unwrap(), sample.iteration);
        assert_eq!(row[2].parse::<u64>().unwrap(), sample.photons);
        let estimated = sample.estimated_error.unwrap();
        assert_eq!(row[8].parse::<f64>().unwrap(), estimated.bounded_fraction);
        let actual = sample.actual.unwrap();
        assert_eq!(row[10].parse::<f64>().unwrap(), actual.rel_rmse);
        assert_eq!(row[12].parse::<f64>().unwrap(), actual.mean_abs_error);
    }
    assert_eq!(dir.entries(), ["run.csv"]);
}

#[test]
fn write_refuses_unknown_extensions_and_non_finite_values() {
    let dir = TempDir::new("write-errors");
    let report = sparse_report();
    for name in ["run.txt", "run", "run.json.bak"] {
        let message = invalid_message(report.write(&dir.path(name)), Operation::WriteReport);
        assert!(message.contains(".json or .csv"), "{message}");
    }
    let error = report.write(&dir.path("run.txt")).unwrap_err().to_string();
    assert!(
        error.starts_with("writing report ") && error.contains("run.txt"),
        "{error}"
    );

    let mut bad = report.clone();
    bad.samples[2].actual.as_mut().unwrap().rel_rmse = f64::INFINITY;
    for name in ["bad.json", "bad.csv"] {
        let message = invalid_message(bad.write(&dir.path(name)), Operation::WriteReport);
        assert!(
            message.contains("sample 2") && message.contains("actual.rel_rmse"),
            "{message}"
        );
    }
    let mut bad = report.clone();
    bad.samples[0].seconds = f64::NAN;
    let message = invalid_message(
        bad.write_json(&dir.path("bad.json")),
        Operation::WriteReport,
    );
    assert!(message.contains("seconds"), "{message}");

    // A directory that does not exist: an I/O error naming the file.
    let error = report
        .write_json(&dir.path("no/such/dir/run.json"))
        .unwrap_err();
    assert!(matches!(error, OutputError::Io { .. }), "{error:?}");
    assert!(dir.entries().is_empty(), "{:?}", dir.entries());
}

#[test]
fn log_schedule_spacing() {
    let mut schedule = LogSchedule::new(0.1, 1.25).unwrap();
    assert_eq!(schedule.next_mark(), 0.1);
    assert!(!schedule.due(0.0));
    assert!(!schedule.due(0.099));
    assert!(schedule.due(0.1));
    assert!(!schedule.due(0.1), "true once per mark");
    assert!((schedule.next_mark() - 0.125).abs() < 1e-15);
    assert!(!schedule.due(0.124));
    assert!(schedule.due(0.13));
    assert!((schedule.next_mark() - 0.15625).abs() < 1e-15);
    assert!(schedule.due(0.16));
    assert!((schedule.next_mark() - 0.1953125).abs() < 1e-15);

    // A jump skips every mark already passed: one sample, then the first mark after it.
    assert!(schedule.due(10.0));
    let next = schedule.next_mark();
    assert!(next > 10.0 && next / 1.25 <= 10.0, "{next}");
    let k = (next / 0.1).ln() / 1.25f64.ln();
    assert!(
        (k - k.round()).abs() < 1e-9,
        "the mark stays on the grid: k = {k}"
    );
    assert!(!schedule.due(10.0));
    assert!(!schedule.due(f64::NAN));
    assert!(!schedule.due(f64::INFINITY));
    assert!(schedule.due(1e6));
    assert!(schedule.next_mark() > 1e6 && schedule.next_mark() / 1.25 <= 1e6);

    // Polling every millisecond for 10 s: marks about every 1.25x, about ten per decade.
    let mut schedule = LogSchedule::new(0.1, 1.25).unwrap();
    let due: Vec<f64> = (0..=10_000)
        .map(|ms| f64::from(ms) / 1000.0)
        .filter(|&t| schedule.due(t))
        .collect();
    assert_eq!(due.len(), 21, "{due:?}"); // 0.1 * 1.25^20 = 8.67 s, ^21 = 10.84 s
    for pair in due.windows(2) {
        let ratio = pair[1] / pair[0];
        assert!((1.15..1.35).contains(&ratio), "{pair:?}");
    }

    for (first, factor) in [
        (0.0, 1.25),
        (-1.0, 1.25),
        (f64::NAN, 2.0),
        (0.1, 1.0),
        (0.1, 0.5),
    ] {
        let error = LogSchedule::new(first, factor).unwrap_err();
        assert!(matches!(error, OutputError::Report { .. }), "{error:?}");
        assert!(error.to_string().contains("log schedule"), "{error}");
    }
}

#[test]
fn plot_to_svg() {
    let dir = TempDir::new("svg");
    let reports = [
        converging_report("SPPM", 0.1),
        converging_report("PPM & friends", 0.3),
        sparse_report(),
    ];
    let path = dir.path("convergence.svg");
    for metric in [PlotMetric::RelRmse, PlotMetric::Rmse] {
        plot_reports(&reports, &path, metric).unwrap();
        let svg = fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        assert!(svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains(&format!("width=\"{}\"", PLOT_SIZE.0)));
        assert!(svg.contains(">SPPM</text>"));
        assert!(svg.contains(">PPM &amp; friends</text>"));
        assert!(svg.contains(">sparse, &quot;quoted&quot; &lt;label&gt;</text>"));
        assert!(svg.contains("stroke-dasharray"));
        assert!(svg.contains(">estimated error</text>"));
        // Decade labels: times from 0.1 s to 0.1 * 1.25^29 = 64.6 s span 0.1 .. 100.
        for label in [">0.1</text>", ">1</text>", ">10</text>", ">100</text>"] {
            assert!(svg.contains(label), "{label}");
        }
        // Balanced tags, as far as a plain count can tell.
        assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }
    assert_eq!(dir.entries(), ["convergence.svg"]);
}

#[test]
fn plot_to_png() {
    let dir = TempDir::new("png");
    let reports = [
        converging_report("SPPM", 0.1),
        converging_report("PPM", 0.3),
    ];
    let path = dir.path("convergence.png");
    plot_reports(&reports, &path, PlotMetric::RelRmse).unwrap();

    let decoder = png::Decoder::new(std::io::BufReader::new(fs::File::open(&path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!((info.width, info.height), PLOT_SIZE);
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let pixels = &pixels[..info.buffer_size()];

    let rgb: Vec<[u8; 3]> = pixels.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    assert_eq!(rgb[0], [255, 255, 255], "white background");
    let count = |color: [u8; 3]| rgb.iter().filter(|&&p| p == color).count();
    // Both report colours (the first two of the palette) are drawn, and so is dark text/axes.
    assert!(count([31, 119, 180]) > 200, "first report's colour");
    assert!(count([255, 127, 14]) > 200, "second report's colour");
    assert!(count([0, 0, 0]) > 500, "axes");
    // Text is antialiased: grey levels that no line colour has.
    let greys = rgb
        .iter()
        .filter(|p| p[0] == p[1] && p[1] == p[2] && (40..200).contains(&p[0]))
        .count();
    assert!(greys > 100, "antialiased text: {greys} grey pixels");
    assert_eq!(dir.entries(), ["convergence.png"]);
}

#[test]
fn plot_errors() {
    let dir = TempDir::new("plot-errors");
    let reports = [converging_report("SPPM", 0.1)];

    let message = invalid_message(
        plot_reports(&reports, &dir.path("plot.pdf"), PlotMetric::Rmse),
        Operation::WritePlot,
    );
    assert!(message.contains(".svg or .png"), "{message}");

    let message = invalid_message(
        plot_reports(&[], &dir.path("plot.svg"), PlotMetric::Rmse),
        Operation::WritePlot,
    );
    assert!(message.contains("no reports"), "{message}");

    // No drawable point: no errors at all, or only times/errors a log axis cannot show.
    let mut empty = sparse_report();
    empty.label = "nothing here".to_string();
    empty.samples.truncate(1);
    let mut zero = converging_report("zero time", 0.1);
    for sample in &mut zero.samples {
        sample.seconds = 0.0;
    }
    for bad in [empty, zero] {
        let label = bad.label.clone();
        let both = [reports[0].clone(), bad];
        for name in ["plot.svg", "plot.png"] {
            let error = plot_reports(&both, &dir.path(name), PlotMetric::RelRmse).unwrap_err();
            let text = error.to_string();
            assert!(
                text.starts_with("writing plot ") && text.contains(name),
                "{text}"
            );
            let message = invalid_message(Err::<(), _>(error), Operation::WritePlot);
            assert!(
                message.contains("report 1") && message.contains(&label),
                "{message}"
            );
        }
    }

    // Relative RMSE needs the image mean for the estimate: without it only the actual error is
    // drawn, and a report that only has an estimate has no point.
    let mut estimate_only = converging_report("estimate only", 0.1);
    for sample in &mut estimate_only.samples {
        sample.actual = None;
        sample.image_mean = None;
    }
    let path = dir.path("estimate.svg");
    assert!(plot_reports(&[estimate_only.clone()], &path, PlotMetric::RelRmse).is_err());
    plot_reports(&[estimate_only], &path, PlotMetric::Rmse).unwrap();
    assert!(fs::read_to_string(&path)
        .unwrap()
        .contains("stroke-dasharray"));
    assert_eq!(dir.entries(), ["estimate.svg"]);
}
