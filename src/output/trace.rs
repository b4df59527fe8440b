//! `--profile FILE.json`: a Chrome trace-event file (the "JSON object format" of the Trace Event
//! Format, read by Perfetto and chrome://tracing) of a render: every timed pass of every
//! iteration as a GPU span from its timestamp queries, nested in a span per iteration, and the
//! host's submit-and-wait and resolve as CPU spans. Complete events (`"ph": "X"`), times in
//! microseconds since the renderer started.
//!
//! The GPU's clock is not the host's: each submission's GPU spans are placed from the host time
//! the submission was made, at their offsets from its first timestamp. The GPU cannot start
//! before the submission, so the placement is never late, and a submission's GPU spans lie
//! inside its host span.

use std::path::Path;

use serde::Serialize;

use super::atomic_file::write_atomically;
use super::{Operation, OutputError};

/// The trace's threads: host work, and the device's queue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Track {
    Host,
    Gpu,
}

impl Track {
    fn tid(self) -> u32 {
        match self {
            Track::Host => 1,
            Track::Gpu => 2,
        }
    }
}

/// One span: a pass, an iteration or a host step.
#[derive(Clone, Debug, PartialEq)]
pub struct Span {
    pub name: String,
    pub track: Track,
    /// Start and length in microseconds, from the renderer's start.
    pub start_us: f64,
    pub duration_us: f64,
    /// The iteration a GPU span belongs to; for a host submission its first iteration.
    pub iteration: Option<u32>,
}

/// The spans of a render, in the order they were recorded.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub spans: Vec<Span>,
}

#[derive(Serialize)]
struct EventOut<'a> {
    name: &'a str,
    cat: &'static str,
    ph: &'static str,
    ts: f64,
    dur: f64,
    pid: u32,
    tid: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    args: Option<ArgsOut>,
}

#[derive(Serialize)]
struct ArgsOut {
    iteration: u32,
}

#[derive(Serialize)]
struct MetadataOut {
    name: &'static str,
    ph: &'static str,
    pid: u32,
    tid: u32,
    args: NameOut,
}

#[derive(Serialize)]
struct NameOut {
    name: &'static str,
}

#[derive(Serialize)]
#[serde(untagged)]
enum AnyEvent<'a> {
    Span(EventOut<'a>),
    Metadata(MetadataOut),
}

#[derive(Serialize)]
struct TraceOut<'a> {
    #[serde(rename = "traceEvents")]
    trace_events: Vec<AnyEvent<'a>>,
    #[serde(rename = "displayTimeUnit")]
    display_time_unit: &'static str,
}

impl Trace {
    pub fn push(&mut self, span: Span) {
        self.spans.push(span);
    }

    /// Writes the trace through a temporary file renamed over `path`. Spans with a non-finite
    /// time are refused (serde_json would write them as null).
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        let operation = Operation::WriteTrace;
        if let Some(bad) = self
            .spans
            .iter()
            .find(|s| !(s.start_us.is_finite() && s.duration_us.is_finite()))
        {
            return Err(OutputError::Invalid {
                operation,
                path: path.to_path_buf(),
                message: format!("span {:?} has a non-finite time", bad.name),
            });
        }
        let names = [(Track::Host, "host"), (Track::Gpu, "GPU queue")];
        let mut events: Vec<AnyEvent> = names
            .iter()
            .map(|(track, name)| {
                AnyEvent::Metadata(MetadataOut {
                    name: "thread_name",
                    ph: "M",
                    pid: 1,
                    tid: track.tid(),
                    args: NameOut { name },
                })
            })
            .collect();
        events.extend(self.spans.iter().map(|s| {
            AnyEvent::Span(EventOut {
                name: &s.name,
                cat: match s.track {
                    Track::Host => "host",
                    Track::Gpu => "gpu",
                },
                ph: "X",
                ts: s.start_us,
                dur: s.duration_us.max(0.0),
                pid: 1,
                tid: s.track.tid(),
                args: s.iteration.map(|iteration| ArgsOut { iteration }),
            })
        }));
        let out = TraceOut {
            trace_events: events,
            display_time_unit: "ms",
        };
        write_atomically(path, operation, |writer| {
            serde_json::to_writer(&mut *writer, &out).map_err(|source| OutputError::Json {
                operation,
                path: path.to_path_buf(),
                source,
            })
        })
    }
}
