//! Streamed outputs: the rows and events a run hands to a sink, written as
//! they come, are the same bytes as the stored writers give for the same
//! run (oracle: `TimeSeries::write_csv` / `write_events_csv` over a
//! recorded run); a sink's write error ends the run with an error (a sink
//! that fails, a writer that fails, `/dev/full`); the figures' decimated
//! copy keeps every row of the default run and gives the same figures.

use nadir_sim::app::{self, AppError, Format, RunOptions};
use nadir_sim::outputs::figures::{paper_figures, Decimated, FigureContext, MAX_FIGURE_ROWS};
use nadir_sim::outputs::{
    create_stream, write_events_csv, CsvRowWriter, Event, EventCsvWriter, RecordSink, Row, Tee,
};
use nadir_sim::run::{self as runner, RunError};
use nadir_sim::scenario::{self, Scenario};
use std::io::{self, Write};
use std::sync::{Arc, Mutex};

/// Half an orbit (306 rows, ~400 kB of CSV), filter in the loop at 1000 s.
fn half_orbit() -> Scenario {
    scn(&[
        "duration.orbits=0.5",
        "output.steady_state_start_s=1500",
        "control.filter_in_loop_after_s=1000",
        // Every sun-sensor sample fused: a sun-sensor update event each (events to stream).
        "filter.dss_updates=\"every_sample\"",
    ])
}

fn scn(sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    scenario::build(None, &sets).expect("valid")
}

/// A writer into shared bytes (so a sink moved to a thread can be read back).
#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<u8>>>);

impl Write for Shared {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Shared {
    fn bytes(&self) -> Vec<u8> {
        self.0.lock().unwrap().clone()
    }
}

/// The recorded run's CSV bytes (the stored writers).
fn stored(scn: &Scenario) -> (Vec<u8>, Vec<u8>, usize, usize) {
    let a = runner::run(scn, true, &mut runner::quiet).unwrap();
    let (mut ts, mut ev) = (Vec::new(), Vec::new());
    a.timeseries.write_csv(&mut ts).unwrap();
    write_events_csv(&a.events, &mut ev).unwrap();
    assert_eq!(
        (a.n_rows, a.n_events),
        (a.timeseries.rows.len(), a.events.len())
    );
    (ts, ev, a.n_rows, a.n_events)
}

#[test]
fn streamed_csv_is_byte_identical_to_the_stored_writers() {
    let scn = half_orbit();
    let (ts_want, ev_want, n_rows, n_events) = stored(&scn);
    assert!(
        n_rows > 300 && n_events > 10,
        "{n_rows} rows, {n_events} events"
    );

    // Directly in the loop.
    let (ts, ev) = (Shared::default(), Shared::default());
    let mut sink = Tee(
        CsvRowWriter::new(ts.clone(), scn.wheels.count).unwrap(),
        EventCsvWriter::new(ev.clone()).unwrap(),
    );
    let a = runner::run_to(&scn, &mut sink, &mut runner::quiet).unwrap();
    sink.finish().unwrap();
    assert!(a.timeseries.rows.is_empty() && a.events.is_empty());
    assert_eq!((a.n_rows, a.n_events), (n_rows, n_events));
    assert!(ts.bytes() == ts_want, "timeseries.csv differs");
    assert!(ev.bytes() == ev_want, "events.csv differs");
    assert!(a.sink_time_s > 0.0 && a.wall_time_s > a.sink_time_s);
}

/// Fails every row from the `n`-th on.
struct FailAt {
    n: usize,
    seen: usize,
}

impl RecordSink for FailAt {
    fn row(&mut self, _: &Row) -> io::Result<()> {
        self.seen += 1;
        if self.seen >= self.n {
            return Err(io::Error::other("disk full (test)"));
        }
        Ok(())
    }
    fn event(&mut self, _: &Event) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_sink_error_ends_the_run_with_an_error() {
    let scn = half_orbit();
    let mut sink = FailAt { n: 100, seen: 0 };
    let mut last_t = 0;
    let r = runner::run_to(&scn, &mut sink, &mut |t| {
        last_t = t;
        runner::Flow::Continue(())
    });
    match r {
        Err(RunError::Write(e)) => assert!(e.to_string().contains("disk full"), "{e}"),
        other => panic!("expected a write error, got {other:?}"),
    }
    // It stopped at row 100 (t = 990 s), not at the end.
    assert_eq!(sink.seen, 100);
    assert!(last_t < scn.duration_ns, "the run went on to {last_t}");
}

/// A writer that fails once `limit` bytes have been written.
struct Limited {
    left: usize,
}

impl Write for Limited {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        if b.len() > self.left {
            return Err(io::Error::other("no space left (test)"));
        }
        self.left -= b.len();
        Ok(b.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_write_error_ends_the_run_at_that_row() {
    // The CSV of the first ~38 rows fits in 50 kB; the next write fails.
    let scn = half_orbit();
    let w = Limited { left: 50_000 };
    let mut csv = CsvRowWriter::new(w, 3).unwrap();
    let mut last_t = 0;
    let mut progress = |t: i64| {
        last_t = t;
        runner::Flow::Continue(())
    };
    match runner::run_to(&scn, &mut csv, &mut progress) {
        Err(RunError::Write(e)) => assert!(e.to_string().contains("no space left"), "{e}"),
        other => panic!("expected a write error, got {other:?}"),
    }
    assert!(last_t < scn.duration_ns, "the run went on to {last_t}");
}

/// A full disk: the error names the file.
#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_ends_the_run_with_an_error_naming_the_file() {
    let scn = half_orbit();
    let path = std::path::Path::new("/dev/full");
    let mut csv = CsvRowWriter::new(create_stream(path).unwrap(), 3).unwrap();
    let e = match runner::run_to(&scn, &mut csv, &mut runner::quiet) {
        Err(RunError::Write(e)) => e,
        // The last rows may still sit in the buffer: then the flush fails.
        Ok(_) => csv.finish().expect_err("writing /dev/full must fail"),
        Err(other) => panic!("{other:?}"),
    };
    let msg = e.to_string();
    assert!(
        msg.contains("/dev/full") && e.kind() == io::ErrorKind::StorageFull,
        "{msg}"
    );
}

/// The default 15-orbit run logs 9,122 rows: the figures' copy keeps all.
#[test]
fn the_default_run_is_not_decimated() {
    let scn = scn(&[]);
    assert_eq!(runner::expected_rows(&scn), 9_122);
    assert_eq!(Decimated::new(runner::expected_rows(&scn), 3).stride(), 1);
    let long = self::scn(&["duration.orbits=150"]);
    assert_eq!(runner::expected_rows(&long), 91_214);
    let d = Decimated::new(runner::expected_rows(&long), 3);
    assert_eq!(d.stride(), 5);
    assert!(d.timeseries().rows.capacity() <= MAX_FIGURE_ROWS);
}

/// Figures drawn from the streamed, decimated copy (k = 1) are those drawn
/// from the recorded series, point for point.
#[test]
fn figures_from_the_decimated_copy_equal_those_from_the_recorded_series() {
    let scn = half_orbit();
    let ctx = FigureContext {
        steady_state_start_s: scn.steady_state_start_ns as f64 * 1e-9,
        filter_in_loop_after_s: scn.control.filter_in_loop_after_s,
        omega0_rad_s: scn.orbit.omega0_rad_s(),
    };
    let a = runner::run(&scn, true, &mut runner::quiet).unwrap();
    let mut d = Decimated::new(runner::expected_rows(&scn), scn.wheels.count);
    runner::run_to(&scn, &mut d, &mut runner::quiet).unwrap();
    assert_eq!(d.stride(), 1);
    assert_eq!(d.timeseries().rows.len(), a.timeseries.rows.len());
    let want = format!("{:?}", paper_figures(&a.timeseries, &ctx));
    let got = format!("{:?}", paper_figures(d.timeseries(), &ctx));
    assert!(got == want, "figures differ");
}

fn tmp_out(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("nadir-stream-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn app_run(scn: &Scenario, name: &str, format: Format) -> std::path::PathBuf {
    let opts = RunOptions {
        out_dir: tmp_out(name),
        format,
        compare_no_compensation: false,
        figures: false,
        force: false,
    };
    let r = app::run_and_write(scn, &opts, &mut |_| {}, &|| false).unwrap();
    assert_eq!(
        r.summary.counters.timeseries_rows,
        runner::expected_rows(scn)
    );
    r.out_dir
}

/// `nadir run`'s streamed files are the stored writers' bytes for the same
/// run: `timeseries.csv` and `events.csv`, and `timeseries.parquet`.
#[test]
fn app_streams_the_same_bytes_as_the_stored_writers() {
    let scn = half_orbit();
    let (ts_want, ev_want, _, n_events) = stored(&scn);
    let out = app_run(&scn, "csv", Format::Csv);
    assert!(std::fs::read(out.join("timeseries.csv")).unwrap() == ts_want);
    assert!(std::fs::read(out.join("events.csv")).unwrap() == ev_want);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["counters"]["events"], n_events);
    let _ = std::fs::remove_dir_all(&out);

    let a = runner::run(&scn, true, &mut runner::quiet).unwrap();
    let mut pq_want = Vec::new();
    nadir_sim::outputs::parquet::write_parquet(&a.timeseries, &mut pq_want).unwrap();
    let out = app_run(&scn, "parquet", Format::Parquet);
    assert!(std::fs::read(out.join("timeseries.parquet")).unwrap() == pq_want);
    assert!(std::fs::read(out.join("events.csv")).unwrap() == ev_want);
    let _ = std::fs::remove_dir_all(&out);
}

/// A cancelled run leaves no output directory.
#[test]
fn a_cancelled_app_run_leaves_nothing() {
    let scn = half_orbit();
    let out_dir = tmp_out("cancel");
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        format: Format::Csv,
        compare_no_compensation: true,
        figures: true,
        force: false,
    };
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let mut progress = |_t: i64| {
        calls.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    };
    let stop = || calls.load(std::sync::atomic::Ordering::SeqCst) > 2;
    match app::run_and_write(&scn, &opts, &mut progress, &stop) {
        Err(AppError::Run(RunError::Cancelled)) => {}
        other => panic!("expected a cancellation, got {other:?}"),
    }
    assert!(!out_dir.exists());
    let parent = out_dir.parent().unwrap();
    let name = out_dir.file_name().unwrap().to_string_lossy().into_owned();
    let partial = std::fs::read_dir(parent)
        .unwrap()
        .filter_map(|e| e.ok())
        .any(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(&format!(".{name}.partial"))
        });
    assert!(!partial, "partial directory left");
    let tmp = std::fs::read_dir(parent)
        .unwrap()
        .filter_map(|e| e.ok())
        .any(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(nadir_sim::outputs::outdir::TMP_PREFIX)
        });
    assert!(!tmp, "temporary file left");
}
