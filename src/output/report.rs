//! Convergence report (DESIGN.md §6): error against run time, logged at geometrically spaced
//! times, as in the progressive error estimation of Hachisuka, Jarosz & Jensen 2010.
//!
//! - [`ReportSample`]: one logged time: seconds, iteration, photons, the estimated error summed up
//!   over the pixels ([`ErrorSummary`]) and, with a reference, the actual error ([`ActualError`]);
//! - [`Report`]: one run (label, scene, device, settings) and its samples, written as JSON or CSV
//!   through a temporary file and a rename, and read back from JSON;
//! - [`LogSchedule`]: when to log, at `first * factor^k` seconds.
//!
//! Every number in a report is finite: the writers refuse a NaN or an infinity (name the sample and
//! field), so a value that cannot be computed is left out (`None`), never written as garbage.
//!
//! JSON layout (`version` 1): `{"format": "sppm-report", "version": 1, "label", "scene", "device",
//! "settings": [[key, value], ...], "samples": [{"seconds", "iteration", "photons", "image_mean",
//! "estimated_error": {"mean", "p50", "p90", "p99", "bounded_fraction"} | null, "actual": {"rmse",
//! "rel_rmse", "rel_mse", "mean_abs_error"} | null}, ...]}`. The CSV has one header row
//! ([`CSV_COLUMNS`]) and one row per sample, with empty cells for missing values.

use std::fs;
use std::io::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::atomic_file::{write_atomically, write_text_atomically};
use super::{Operation, OutputError};

/// The `format` field of a report's JSON.
const JSON_FORMAT: &str = "sppm-report";
/// The `version` field of a report's JSON: the layout [`Report::read_json`] reads.
const JSON_VERSION: u32 = 1;

/// The CSV header, in column order. `estimated_*` are the fields of [`ErrorSummary`]; `rmse` to
/// `mean_abs_error` those of [`ActualError`].
pub const CSV_COLUMNS: [&str; 13] = [
    "seconds",
    "iteration",
    "photons",
    "image_mean",
    "estimated_mean",
    "estimated_p50",
    "estimated_p90",
    "estimated_p99",
    "estimated_bounded_fraction",
    "rmse",
    "rel_rmse",
    "rel_mse",
    "mean_abs_error",
];

/// The estimated error bound of every pixel (Hachisuka, Jarosz & Jensen 2010), summed up over the
/// image. All but `bounded_fraction` are in radiance, like the image.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorSummary {
    /// Mean over the pixels of the estimated bound.
    pub mean: f64,
    /// Median (50th percentile) of the per-pixel bound.
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    /// Fraction of pixels whose estimated bound is below the user's threshold, in `[0, 1]`.
    pub bounded_fraction: f64,
}

/// Error of the image against a reference (see [`Metrics`](super::Metrics) for the definitions).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActualError {
    /// `sqrt(mean((img - ref)^2))`.
    pub rmse: f64,
    /// `rmse / mean(ref)`.
    pub rel_rmse: f64,
    /// `mean((img - ref)^2 / (ref^2 + REL_MSE_EPSILON))`.
    pub rel_mse: f64,
    /// `mean(|img - ref|)`.
    pub mean_abs_error: f64,
}

/// One logged time of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportSample {
    /// Run time since the start of rendering.
    pub seconds: f64,
    /// Iterations completed.
    pub iteration: u32,
    /// Photons emitted in all iterations so far.
    pub photons: u64,
    /// `mean(img)` over pixels and channels: what [`plot_reports`](super::plot_reports) divides
    /// the estimated error by to plot it beside the relative RMSE.
    #[serde(default)]
    pub image_mean: Option<f64>,
    #[serde(default)]
    pub estimated_error: Option<ErrorSummary>,
    /// Only with a reference.
    #[serde(default)]
    pub actual: Option<ActualError>,
}

/// The convergence log of one run: what ran, where, with which settings, and its samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Names the run in plot legends ("SPPM", "PPM", "RTX 4090").
    pub label: String,
    pub scene: String,
    pub device: String,
    /// Settings as key-value pairs, in the order given (a JSON array of `[key, value]` pairs).
    pub settings: Vec<(String, String)>,
    pub samples: Vec<ReportSample>,
}

/// What the JSON file holds: a format marker and version beside the report's fields.
#[derive(Serialize)]
struct JsonOut<'a> {
    format: &'a str,
    version: u32,
    #[serde(flatten)]
    report: &'a Report,
}

impl Report {
    /// Writes JSON for a `.json` path, CSV for a `.csv` path (case-insensitive); any other
    /// extension is an error naming the file.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("json") => self.write_json(path),
            Some("csv") => self.write_csv(path),
            _ => Err(OutputError::Invalid {
                operation: Operation::WriteReport,
                path: path.to_path_buf(),
                message: "unknown report format: the file name must end in .json or .csv"
                    .to_string(),
            }),
        }
    }

    /// Writes the report as pretty-printed JSON (layout in the module docs) through a temporary
    /// file renamed over `path`. Refuses non-finite numbers.
    pub fn write_json(&self, path: &Path) -> Result<(), OutputError> {
        let operation = Operation::WriteReport;
        self.check().map_err(|message| OutputError::Invalid {
            operation,
            path: path.to_path_buf(),
            message,
        })?;
        let json = JsonOut {
            format: JSON_FORMAT,
            version: JSON_VERSION,
            report: self,
        };
        write_atomically(path, operation, |writer| {
            serde_json::to_writer_pretty(&mut *writer, &json).map_err(|source| {
                OutputError::Json {
                    operation,
                    path: path.to_path_buf(),
                    source,
                }
            })?;
            writer.write_all(b"\n").map_err(|source| OutputError::Io {
                operation,
                path: path.to_path_buf(),
                source,
            })
        })
    }

    /// Writes one header row ([`CSV_COLUMNS`]) and one row per sample, empty cells for missing
    /// values, through a temporary file renamed over `path`. The run's label, scene, device and
    /// settings are only in the JSON. Refuses non-finite numbers.
    pub fn write_csv(&self, path: &Path) -> Result<(), OutputError> {
        let operation = Operation::WriteReport;
        self.check().map_err(|message| OutputError::Invalid {
            operation,
            path: path.to_path_buf(),
            message,
        })?;
        let text = self.csv_text();
        write_text_atomically(path, operation, &text)
    }

    /// Reads a report written by [`write_json`](Report::write_json); errors name the file and say
    /// whether it is unreadable, not JSON, not a report, of another version, or holds bad values.
    pub fn read_json(path: &Path) -> Result<Report, OutputError> {
        let operation = Operation::ReadReport;
        let invalid = |message: String| OutputError::Invalid {
            operation,
            path: path.to_path_buf(),
            message,
        };
        let bytes = fs::read(path).map_err(|source| OutputError::Io {
            operation,
            path: path.to_path_buf(),
            source,
        })?;
        // Check the marker first, so a JSON file of another kind gets a plain answer rather than
        // "missing field".
        #[derive(Deserialize)]
        struct Marker {
            format: Option<String>,
            version: Option<u32>,
        }
        let marker: Marker =
            serde_json::from_slice(&bytes).map_err(|source| OutputError::Json {
                operation,
                path: path.to_path_buf(),
                source,
            })?;
        if marker.format.as_deref() != Some(JSON_FORMAT) {
            return Err(invalid(format!(
                "not an sppm report (no \"format\": \"{JSON_FORMAT}\")"
            )));
        }
        if marker.version != Some(JSON_VERSION) {
            return Err(invalid(format!(
                "report version {} is not supported (this build reads version {JSON_VERSION})",
                marker
                    .version
                    .map_or_else(|| "missing".to_string(), |v| v.to_string())
            )));
        }
        // The report's own fields; serde skips the marker's.
        let report: Report =
            serde_json::from_slice(&bytes).map_err(|source| OutputError::Json {
                operation,
                path: path.to_path_buf(),
                source,
            })?;
        report.check().map_err(invalid)?;
        Ok(report)
    }

    /// The CSV text: header row and one row per sample, `\n` line ends.
    fn csv_text(&self) -> String {
        let mut text = CSV_COLUMNS.join(",");
        text.push('\n');
        for sample in &self.samples {
            let estimated = sample.estimated_error.as_ref();
            let actual = sample.actual.as_ref();
            let number = |value: Option<f64>| value.map(csv_number).unwrap_or_default();
            let cells = [
                csv_number(sample.seconds),
                sample.iteration.to_string(),
                sample.photons.to_string(),
                number(sample.image_mean),
                number(estimated.map(|e| e.mean)),
                number(estimated.map(|e| e.p50)),
                number(estimated.map(|e| e.p90)),
                number(estimated.map(|e| e.p99)),
                number(estimated.map(|e| e.bounded_fraction)),
                number(actual.map(|a| a.rmse)),
                number(actual.map(|a| a.rel_rmse)),
                number(actual.map(|a| a.rel_mse)),
                number(actual.map(|a| a.mean_abs_error)),
            ];
            text.push_str(&cells.join(","));
            text.push('\n');
        }
        text
    }

    /// `Err(message)` naming the first sample and field whose value a report cannot hold.
    fn check(&self) -> Result<(), String> {
        for (index, sample) in self.samples.iter().enumerate() {
            let fail = |field: &str, value: f64, rule: &str| {
                Err(format!(
                    "sample {index} (at {} s): {field} is {value}, {rule}",
                    sample.seconds
                ))
            };
            let finite = "but a report holds only finite numbers (leave a missing value None)";
            if !sample.seconds.is_finite() || sample.seconds < 0.0 {
                return fail("seconds", sample.seconds, "not a finite time >= 0");
            }
            if let Some(mean) = sample.image_mean {
                if !mean.is_finite() {
                    return fail("image_mean", mean, finite);
                }
            }
            if let Some(e) = &sample.estimated_error {
                for (field, value) in [
                    ("estimated_error.mean", e.mean),
                    ("estimated_error.p50", e.p50),
                    ("estimated_error.p90", e.p90),
                    ("estimated_error.p99", e.p99),
                ] {
                    if !value.is_finite() {
                        return fail(field, value, finite);
                    }
                }
                if !(0.0..=1.0).contains(&e.bounded_fraction) {
                    return fail(
                        "estimated_error.bounded_fraction",
                        e.bounded_fraction,
                        "not a fraction in [0, 1]",
                    );
                }
            }
            if let Some(a) = &sample.actual {
                for (field, value) in [
                    ("actual.rmse", a.rmse),
                    ("actual.rel_rmse", a.rel_rmse),
                    ("actual.rel_mse", a.rel_mse),
                    ("actual.mean_abs_error", a.mean_abs_error),
                ] {
                    if !value.is_finite() {
                        return fail(field, value, finite);
                    }
                }
            }
        }
        Ok(())
    }
}

/// Shortest text that reads back as the same `f64`, with an exponent only for very large or small
/// magnitudes (`0.125`, `3.0`, `1e-7`): what spreadsheets, pandas and gnuplot all parse.
fn csv_number(value: f64) -> String {
    format!("{value:?}")
}

/// Geometrically spaced log times: marks at `first_seconds * factor^k`, `k = 0, 1, 2, ...`, so a
/// log-log plot gets evenly spaced points (factor 1.25: about ten per decade).
#[derive(Clone, Debug, PartialEq)]
pub struct LogSchedule {
    first_seconds: f64,
    factor: f64,
    /// `k` of the next mark.
    next: u64,
}

impl LogSchedule {
    /// Marks at `first_seconds`, `first_seconds * factor`, ...; `first_seconds` must be finite and
    /// positive, `factor` finite and greater than 1.
    pub fn new(first_seconds: f64, factor: f64) -> Result<LogSchedule, OutputError> {
        let error = |message: String| OutputError::Report {
            operation: format!("making a log schedule (first {first_seconds} s, factor {factor})"),
            message,
        };
        if !(first_seconds.is_finite() && first_seconds > 0.0) {
            return Err(error(
                "the first mark must be a finite time > 0".to_string(),
            ));
        }
        if !(factor.is_finite() && factor > 1.0) {
            return Err(error("the factor must be finite and > 1".to_string()));
        }
        Ok(LogSchedule {
            first_seconds,
            factor,
            next: 0,
        })
    }

    /// True once when `elapsed_seconds` has reached the next mark (`>=`); the next mark then moves
    /// past `elapsed_seconds`, skipping every mark already passed, so a long iteration yields one
    /// sample, not a burst. False for a non-finite `elapsed_seconds`.
    pub fn due(&mut self, elapsed_seconds: f64) -> bool {
        if !elapsed_seconds.is_finite() || elapsed_seconds < self.next_mark() {
            return false;
        }
        // The smallest k with mark(k) > elapsed, from the closed form and then exactly.
        let estimate =
            ((elapsed_seconds / self.first_seconds).ln() / self.factor.ln()).floor() + 1.0;
        let mut k = if estimate.is_finite() && estimate > self.next as f64 {
            estimate as u64
        } else {
            self.next + 1
        };
        while self.mark(k) <= elapsed_seconds {
            k += 1;
        }
        while k > self.next + 1 && self.mark(k - 1) > elapsed_seconds {
            k -= 1;
        }
        self.next = k;
        true
    }

    /// The time at which [`due`](LogSchedule::due) next returns true.
    pub fn next_mark(&self) -> f64 {
        self.mark(self.next)
    }

    pub fn first_seconds(&self) -> f64 {
        self.first_seconds
    }

    pub fn factor(&self) -> f64 {
        self.factor
    }

    /// `first * factor^k`, computed from `k` rather than by repeated multiplication, so marks do
    /// not drift.
    fn mark(&self, k: u64) -> f64 {
        self.first_seconds * self.factor.powf(k as f64)
    }
}
