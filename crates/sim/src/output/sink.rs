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
//!   [`crate::parquet::ParquetStreamWriter`] Parquet a row group at a time,
//!   [`crate::figures::Decimated`] keeps the figures' bounded copy;
//! * [`Tee`] hands everything to two sinks, `Option<S>` to one or none;
//! * [`BackgroundSink`] runs a sink on its own thread, fed in fixed blocks of
//!   rows and events, so the formatting and the file writes stay out of the
//!   simulation loop;
//! * [`create_stream`] opens a buffered file whose write errors name it.
//!
//! Invariants: rows reach a sink in time order and events in time order;
//! a sink's error ends the run (`runner::RunError::Write`), it never panics;
//! [`RecordSink::finish`] is called once, by the sink's owner, after the
//! run (never by the runner), and a sink dropped without it writes no
//! trailer (a cancelled run's files are incomplete and removed with the
//! temporary output directory). Memory: [`BackgroundSink`] holds
//! [`BLOCKS`] blocks of [`BLOCK_ROWS`] rows and [`BLOCK_EVENTS`] events,
//! allocated when it is created; nothing grows with the run's duration
//! except in [`Recorded`].
//!
//! Verified by `crates/sim/tests/streaming.rs` (streamed files byte-identical
//! to the stored writers, a failing sink ends the run with an error, blocks
//! and thread under a write error).

use super::{CsvRowWriter, Event, EventCsvWriter, OutputError, Row, TimeSeries};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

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
    let file = std::fs::File::create(path).map_err(|e| OutputError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(BufWriter::with_capacity(
        STREAM_BUF,
        NamedFile {
            file,
            path: path.to_path_buf(),
        },
    ))
}

/// Rows per block handed to a [`BackgroundSink`]'s thread (43 simulated
/// minutes at the default 10 s rows).
pub const BLOCK_ROWS: usize = 256;
/// Events per block.
pub const BLOCK_EVENTS: usize = 1024;
/// Blocks of a [`BackgroundSink`]: one being filled, the others queued or
/// being written (when all are out, the loop waits for the writer).
pub const BLOCKS: usize = 3;

/// Rows and events on their way to the writer thread.
struct Block {
    rows: Vec<Row>,
    events: Vec<Event>,
}

impl Block {
    fn new() -> Self {
        Block {
            rows: Vec::with_capacity(BLOCK_ROWS),
            events: Vec::with_capacity(BLOCK_EVENTS),
        }
    }
    fn is_full(&self) -> bool {
        self.rows.len() >= BLOCK_ROWS || self.events.len() >= BLOCK_EVENTS
    }
}

enum Msg {
    Block(Block),
    Finish,
}

/// A sink run on its own thread. The loop side copies each row and event
/// into the current block (no allocation, no formatting); a full block goes
/// to the thread, which hands its rows, then its events, to the inner sink
/// and returns the emptied block. The inner sink sees the rows in order and
/// the events in order (the interleaving of rows with events is not kept).
/// An error of the inner sink stops the thread; the next full block (or
/// [`RecordSink::finish`]) returns that error. Dropping it unfinished stops
/// the thread without finishing the inner sink.
pub struct BackgroundSink {
    block: Block,
    to_writer: Option<SyncSender<Msg>>,
    free: Receiver<Block>,
    thread: Option<JoinHandle<io::Result<()>>>,
}

impl std::fmt::Debug for BackgroundSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BackgroundSink")
            .field("rows_pending", &self.block.rows.len())
            .field("events_pending", &self.block.events.len())
            .finish()
    }
}

impl BackgroundSink {
    /// Start the writer thread for `inner`, allocating the [`BLOCKS`] blocks.
    pub fn spawn(inner: Box<dyn RecordSink + Send>) -> io::Result<Self> {
        let (to_writer, from_loop) = sync_channel::<Msg>(BLOCKS);
        let (to_loop, free) = sync_channel::<Block>(BLOCKS);
        for _ in 1..BLOCKS {
            // Cannot fail: the receiver is alive and there is room.
            let _ = to_loop.send(Block::new());
        }
        let thread = std::thread::Builder::new()
            .name("nadir-writer".into())
            .spawn(move || write_blocks(inner, from_loop, to_loop))?;
        Ok(BackgroundSink {
            block: Block::new(),
            to_writer: Some(to_writer),
            free,
            thread: Some(thread),
        })
    }

    /// Hand the current block to the thread and take an empty one.
    fn send_block(&mut self) -> io::Result<()> {
        let fresh = match self.free.recv() {
            Ok(b) => b,
            Err(_) => return Err(self.stopped()),
        };
        let full = std::mem::replace(&mut self.block, fresh);
        self.send(Msg::Block(full))
    }

    fn send(&mut self, m: Msg) -> io::Result<()> {
        let sent = self.to_writer.as_ref().map(|tx| tx.send(m).is_ok());
        if sent == Some(true) {
            Ok(())
        } else {
            Err(self.stopped())
        }
    }

    /// The thread has stopped early: its error.
    fn stopped(&mut self) -> io::Error {
        self.to_writer = None;
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(Err(e))) => e,
            Some(Ok(Ok(()))) | None => io::Error::other("the output writer has stopped"),
            Some(Err(_)) => io::Error::other("the output writer panicked"),
        }
    }
}

/// The writer thread: every block into `inner`, then `finish` when asked.
fn write_blocks(
    mut inner: Box<dyn RecordSink + Send>,
    from_loop: Receiver<Msg>,
    to_loop: SyncSender<Block>,
) -> io::Result<()> {
    for m in from_loop {
        let mut b = match m {
            Msg::Block(b) => b,
            Msg::Finish => return inner.finish(),
        };
        for r in &b.rows {
            inner.row(r)?;
        }
        for e in &b.events {
            inner.event(e)?;
        }
        b.rows.clear();
        b.events.clear();
        // The loop side may be gone (dropped unfinished): nothing to return to.
        let _ = to_loop.send(b);
    }
    Ok(())
}

impl RecordSink for BackgroundSink {
    #[inline]
    fn row(&mut self, row: &Row) -> io::Result<()> {
        self.block.rows.push(*row);
        if self.block.is_full() {
            self.send_block()?;
        }
        Ok(())
    }
    #[inline]
    fn event(&mut self, event: &Event) -> io::Result<()> {
        self.block.events.push(*event);
        if self.block.is_full() {
            self.send_block()?;
        }
        Ok(())
    }
    /// Send the last block, let the inner sink finish, join the thread.
    fn finish(&mut self) -> io::Result<()> {
        if !self.block.rows.is_empty() || !self.block.events.is_empty() {
            self.send_block()?;
        }
        self.send(Msg::Finish)?;
        self.to_writer = None;
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(io::Error::other("the output writer panicked")),
            None => Err(io::Error::other("the output writer has stopped")),
        }
    }
}

impl Drop for BackgroundSink {
    fn drop(&mut self) {
        // Closing the channel stops the thread after its current block.
        self.to_writer = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
