//! Record sinks: where a run's time-series rows and events go as the loop
//! produces them ([`RecordSink`]), so that no output needs the whole run in
//! memory.
//!
//! * [`Recorded`] keeps everything in a [`TimeSeries`] and a `Vec<Event>`
//!   (preallocated; `runner::run(…, record = true)` for tests and callers
//!   that want the data);
//! * [`CsvRowWriter`] and [`EventCsvWriter`] stream `timeseries.csv` and
//!   `events.csv` (the same bytes as [`TimeSeries::write_csv`] and
//!   [`super::write_events_csv`], which are these writers over stored data),
//!   [`crate::outputs::parquet::ParquetStreamWriter`] Parquet a row group at a time,
//!   [`crate::outputs::figures::Decimated`] keeps the figures' bounded copy;
//! * [`Tee`] hands everything to two sinks, `Option<S>` to one or none;
//! * [`create_stream`] opens a buffered file whose write errors name it.
//!
//! The sinks run in the loop's thread, a call per row (every
//! `output.interval_s`) and per event; the runner times those calls apart
//! (`RunResult::sink_time_s`) and leaves them out of the loop's wall time.
//! (A writer thread fed in blocks was tried: on this project's 2-vCPU
//! machine work on the second vCPU slows the loop, and it made the loop
//! 3.6 % slower; `benchmarks/results/2026-12-24-memory.md`.)
//!
//! Invariants: rows reach a sink in time order and events in time order;
//! a sink's error ends the run (`runner::RunError::Write`), it never panics;
//! [`RecordSink::finish`] is called once, by the sink's owner, after the
//! run (never by the runner), and a sink dropped without it writes no
//! trailer (a cancelled run's files are incomplete and removed with the
//! temporary output directory). Memory: a streamed file holds its
//! [`STREAM_BUF`]-byte buffer; nothing grows with the run's duration
//! except in [`Recorded`].
//!
//! Verified by `crates/sim/tests/streaming.rs` (streamed files byte-identical
//! to the stored writers, a failing sink or a failing file ends the run with
//! an error).

use super::{CsvRowWriter, Event, EventCsvWriter, Row, TimeSeries};
use crate::outputs::outdir::OutputError;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Receives a run's rows and events as they are produced.
pub trait RecordSink {
    /// One time-series row (every `output.interval_s`, in time order).
    fn row(&mut self, row: &Row) -> io::Result<()>;
    /// One event (in time order); ignored unless a sink wants events.
    fn event(&mut self, _event: &Event) -> io::Result<()> {
        Ok(())
    }
    /// The run is over: write what is buffered (and any trailer) and flush.
    /// Called once, by the owner, after a successful run.
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl<S: RecordSink + ?Sized> RecordSink for &mut S {
    fn row(&mut self, row: &Row) -> io::Result<()> {
        (**self).row(row)
    }
    fn event(&mut self, event: &Event) -> io::Result<()> {
        (**self).event(event)
    }
    fn finish(&mut self) -> io::Result<()> {
        (**self).finish()
    }
}

impl<S: RecordSink + ?Sized> RecordSink for Box<S> {
    fn row(&mut self, row: &Row) -> io::Result<()> {
        (**self).row(row)
    }
    fn event(&mut self, event: &Event) -> io::Result<()> {
        (**self).event(event)
    }
    fn finish(&mut self) -> io::Result<()> {
        (**self).finish()
    }
}

/// `None` takes nothing (an optional output, e.g. no figures).
impl<S: RecordSink> RecordSink for Option<S> {
    fn row(&mut self, row: &Row) -> io::Result<()> {
        self.as_mut().map_or(Ok(()), |s| s.row(row))
    }
    fn event(&mut self, event: &Event) -> io::Result<()> {
        self.as_mut().map_or(Ok(()), |s| s.event(event))
    }
    fn finish(&mut self) -> io::Result<()> {
        self.as_mut().map_or(Ok(()), |s| s.finish())
    }
}

/// Both sinks get everything, the first one first.
#[derive(Debug)]
pub struct Tee<A, B>(pub A, pub B);

impl<A: RecordSink, B: RecordSink> RecordSink for Tee<A, B> {
    fn row(&mut self, row: &Row) -> io::Result<()> {
        self.0.row(row)?;
        self.1.row(row)
    }
    fn event(&mut self, event: &Event) -> io::Result<()> {
        self.0.event(event)?;
        self.1.event(event)
    }
    fn finish(&mut self) -> io::Result<()> {
        self.0.finish()?;
        self.1.finish()
    }
}

/// Everything kept in memory, in preallocated storage: rows beyond the
/// row capacity are dropped (the runner sizes it from the duration, so
/// none are), events grow amortised.
#[derive(Clone, Debug, Default)]
pub struct Recorded {
    /// The rows.
    pub timeseries: TimeSeries,
    /// The events.
    pub events: Vec<Event>,
}

impl Recorded {
    /// Room for `rows` rows and `events` events.
    pub fn with_capacity(rows: usize, events: usize, n_wheels: usize) -> Self {
        Recorded {
            timeseries: TimeSeries::with_capacity(rows, n_wheels),
            events: Vec::with_capacity(events),
        }
    }
}

impl RecordSink for Recorded {
    fn row(&mut self, row: &Row) -> io::Result<()> {
        let rows = &mut self.timeseries.rows;
        if rows.len() < rows.capacity() {
            rows.push(*row);
        }
        Ok(())
    }
    fn event(&mut self, event: &Event) -> io::Result<()> {
        self.events.push(*event);
        Ok(())
    }
}

impl<W: Write> RecordSink for CsvRowWriter<W> {
    fn row(&mut self, row: &Row) -> io::Result<()> {
        self.write_row(row)
    }
    fn finish(&mut self) -> io::Result<()> {
        self.flush()
    }
}

/// Takes the events only.
impl<W: Write> RecordSink for EventCsvWriter<W> {
    fn row(&mut self, _row: &Row) -> io::Result<()> {
        Ok(())
    }
    fn event(&mut self, event: &Event) -> io::Result<()> {
        self.write_event(event)
    }
    fn finish(&mut self) -> io::Result<()> {
        self.flush()
    }
}

/// A file whose I/O errors carry its path (`<path>: <OS message>`).
#[derive(Debug)]
pub struct NamedFile {
    file: std::fs::File,
    path: PathBuf,
}

impl NamedFile {
    fn err(&self, e: io::Error) -> io::Error {
        io::Error::new(e.kind(), format!("{}: {e}", self.path.display()))
    }
}

impl Write for NamedFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf).map_err(|e| self.err(e))
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.flush().map_err(|e| self.err(e))
    }
}

/// Buffer of a streamed output file.
pub const STREAM_BUF: usize = 256 << 10;

/// Create (truncate) `path` for streaming: a [`STREAM_BUF`]-byte buffered
/// [`NamedFile`].
pub fn create_stream(path: &Path) -> Result<BufWriter<NamedFile>, OutputError> {
    create_stream_named(path, path)
}

/// [`create_stream`] at `path`, with I/O errors naming `name` (a staged
/// file's final path rather than its temporary one).
pub fn create_stream_named(path: &Path, name: &Path) -> Result<BufWriter<NamedFile>, OutputError> {
    let file = std::fs::File::create(path).map_err(|e| OutputError::Io {
        path: name.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(BufWriter::with_capacity(
        STREAM_BUF,
        NamedFile {
            file,
            path: name.to_path_buf(),
        },
    ))
}
