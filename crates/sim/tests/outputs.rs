//! Output formats: the time-series header has every column the issue
//! requires, spelled exactly; docs/outputs.md documents every column; time
//! and float formatting.

use nadir_sim::outputs::parquet::ParquetStreamWriter;
use nadir_sim::outputs::{write_f64, write_time_ns, RecordSink, TimeSeries, COLUMNS, N_COLS};

const REQUIRED: &[&str] = &[
    "t_s",
    "mode",
    "r_eci_x_m",
    "r_eci_y_m",
    "r_eci_z_m",
    "v_eci_x_m_s",
    "v_eci_y_m_s",
    "v_eci_z_m_s",
    "sun_eci_x",
    "sun_eci_y",
    "sun_eci_z",
    "eclipse",
    "lat_deg",
    "lon_deg",
    "roll_true_deg",
    "pitch_true_deg",
    "yaw_true_deg",
    "roll_est_deg",
    "pitch_est_deg",
    "yaw_est_deg",
    "roll_err_deg",
    "pitch_err_deg",
    "yaw_err_deg",
    "rate_x_deg_s",
    "rate_y_deg_s",
    "rate_z_deg_s",
    "drift_true_x_deg_h",
    "drift_true_y_deg_h",
    "drift_true_z_deg_h",
    "drift_est_x_deg_h",
    "drift_est_y_deg_h",
    "drift_est_z_deg_h",
    "es_roll_meas_deg",
    "es_pitch_meas_deg",
    "es_roll_sys_true_deg",
    "es_roll_sys_est_deg",
    "es_pitch_sys_true_deg",
    "es_pitch_sys_est_deg",
    "orbit_rate_var_true_rad_s",
    "orbit_rate_var_est_rad_s",
    "sps_orbit_rate_x_rad_s",
    "sps_orbit_rate_y_rad_s",
    "sps_orbit_rate_z_rad_s",
    "wheel_h_x_nms",
    "wheel_h_y_nms",
    "wheel_h_z_nms",
];

#[test]
fn header_has_every_required_column_and_sigmas() {
    let ts = TimeSeries {
        rows: vec![[0.0; N_COLS]],
        n_wheels: 3,
    };
    let mut v = Vec::new();
    ts.write_csv(&mut v).unwrap();
    let text = String::from_utf8(v).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for r in REQUIRED {
        assert!(header.contains(r), "missing column {r}");
    }
    assert!(
        !header.contains(&"wheel_h_s_nms"),
        "4th wheel column only with 4 wheels"
    );
    assert_eq!(
        header.iter().filter(|h| h.starts_with("sigma_")).count(),
        12
    );
    assert_eq!(
        text.lines().nth(1).unwrap().split(',').count(),
        header.len()
    );
}

#[test]
fn docs_outputs_md_documents_every_column() {
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/outputs.md"
    ))
    .unwrap();
    for c in COLUMNS {
        assert!(
            doc.contains(&format!("`{}`", c.name)),
            "docs/outputs.md lacks `{}`",
            c.name
        );
    }
}

#[test]
fn number_formats() {
    let f = |v: f64| {
        let mut b = Vec::new();
        write_f64(&mut b, v).unwrap();
        String::from_utf8(b).unwrap()
    };
    assert_eq!(f(0.25), "0.25");
    assert_eq!(f(-1.5e-18), "-1.5e-18");
    assert_eq!(f(0.0), "0");
    assert_eq!(f(f64::NAN), "NaN");
    assert_eq!(f(7.2e6), "7200000");
    assert_eq!(f(1.0e-18).parse::<f64>().unwrap(), 1.0e-18);
    let t = |ns: i64| {
        let mut b = Vec::new();
        write_time_ns(&mut b, ns).unwrap();
        String::from_utf8(b).unwrap()
    };
    assert_eq!(t(1_410_007_040_000), "1410.00704");
    assert_eq!(t(10_000_000_000), "10");
    assert_eq!(t(32_768_000), "0.032768");
}

fn small_series() -> TimeSeries {
    let mut rows = Vec::new();
    for k in 0..20 {
        let mut r = [0.0; N_COLS];
        for (i, v) in r.iter_mut().enumerate() {
            *v = (k * N_COLS + i) as f64 * 0.37 - 3.0;
        }
        r[nadir_sim::outputs::Col::T as usize] = k as f64 * 10.0;
        r[nadir_sim::outputs::Col::MODE as usize] = (k % 2) as f64;
        r[nadir_sim::outputs::Col::ECLIPSE as usize] = 1.0;
        r[nadir_sim::outputs::Col::NEES as usize] = f64::NAN;
        rows.push(r);
    }
    TimeSeries { rows, n_wheels: 3 }
}

#[test]
fn parquet_structure() {
    let ts = small_series();
    let mut b = Vec::new();
    nadir_sim::outputs::parquet::write_parquet(&ts, &mut b).unwrap();
    assert_eq!(&b[..4], b"PAR1");
    assert_eq!(&b[b.len() - 4..], b"PAR1");
    let footer = u32::from_le_bytes(b[b.len() - 8..b.len() - 4].try_into().unwrap()) as usize;
    assert!(footer > 0 && footer < b.len() - 12);
    // Data: 2 INT32 columns, the rest DOUBLE, 20 rows each, plus page headers and the footer.
    let n_cols = (0..N_COLS).filter(|&i| ts.written(i)).count();
    let data = 20 * (2 * 4 + (n_cols - 2) * 8);
    assert!(b.len() > data + footer + 12, "{} bytes", b.len());
    // The first column's values (t_s) follow its page header, little-endian f64.
    let needle = 10.0f64.to_le_bytes();
    assert!(b.windows(8).any(|w| w == needle));
}

/// A Thrift compact-protocol value (enough to read a Parquet footer back).
#[derive(Debug)]
enum Thrift {
    Int(i64),
    Bin(Vec<u8>),
    List(Vec<Thrift>),
    Struct(Vec<(i16, Thrift)>),
}

impl Thrift {
    fn field(&self, id: i16) -> &Thrift {
        match self {
            Thrift::Struct(f) => &f.iter().find(|(i, _)| *i == id).expect("field").1,
            _ => panic!("not a struct"),
        }
    }
    fn int(&self) -> i64 {
        match self {
            Thrift::Int(v) => *v,
            _ => panic!("not an integer"),
        }
    }
    fn bin(&self) -> &[u8] {
        match self {
            Thrift::Bin(v) => v,
            _ => panic!("not binary"),
        }
    }
    fn list(&self) -> &[Thrift] {
        match self {
            Thrift::List(v) => v,
            _ => panic!("not a list"),
        }
    }
}

/// An independent compact-protocol reader (the Thrift specification's
/// compact protocol: varints, zigzag integers, field-id deltas, list headers).
struct Reader<'a> {
    b: &'a [u8],
    i: usize,
}

impl Reader<'_> {
    fn byte(&mut self) -> u8 {
        self.i += 1;
        self.b[self.i - 1]
    }
    fn varint(&mut self) -> u64 {
        let (mut v, mut shift) = (0u64, 0);
        loop {
            let b = self.byte();
            v |= ((b & 0x7f) as u64) << shift;
            if b & 0x80 == 0 {
                return v;
            }
            shift += 7;
        }
    }
    fn zigzag(&mut self) -> i64 {
        let v = self.varint();
        (v >> 1) as i64 ^ -((v & 1) as i64)
    }
    fn value(&mut self, ty: u8) -> Thrift {
        match ty {
            1 => Thrift::Int(1),
            2 => Thrift::Int(0),
            3 => Thrift::Int(self.byte() as i8 as i64),
            4..=6 => Thrift::Int(self.zigzag()),
            8 => {
                let n = self.varint() as usize;
                self.i += n;
                Thrift::Bin(self.b[self.i - n..self.i].to_vec())
            }
            9 => {
                let h = self.byte();
                let n = if h >> 4 == 15 {
                    self.varint() as usize
                } else {
                    (h >> 4) as usize
                };
                Thrift::List((0..n).map(|_| self.value(h & 15)).collect())
            }
            12 => self.strukt(),
            _ => panic!("type {ty}"),
        }
    }
    fn strukt(&mut self) -> Thrift {
        let (mut fields, mut last) = (Vec::new(), 0i16);
        loop {
            let h = self.byte();
            if h == 0 {
                return Thrift::Struct(fields);
            }
            let id = if h >> 4 == 0 {
                self.zigzag() as i16
            } else {
                last + (h >> 4) as i16
            };
            last = id;
            fields.push((id, self.value(h & 15)));
        }
    }
}

/// The footer (`FileMetaData`) of a Parquet file, checking the magic and length.
fn footer(b: &[u8]) -> Thrift {
    assert_eq!(&b[..4], b"PAR1");
    assert_eq!(&b[b.len() - 4..], b"PAR1");
    let n = u32::from_le_bytes(b[b.len() - 8..b.len() - 4].try_into().unwrap()) as usize;
    let start = b.len() - 8 - n;
    let mut r = Reader {
        b: &b[start..b.len() - 8],
        i: 0,
    };
    let m = r.strukt();
    assert_eq!(r.i, n, "footer length");
    m
}

fn long_series(n: usize) -> TimeSeries {
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        let mut r = [0.0; N_COLS];
        for (i, v) in r.iter_mut().enumerate() {
            *v = (k * N_COLS + i) as f64 * 0.37 - 3.0;
        }
        r[nadir_sim::outputs::Col::T as usize] = k as f64 * 10.0;
        r[nadir_sim::outputs::Col::MODE as usize] = (k % 2) as f64;
        r[nadir_sim::outputs::Col::ECLIPSE as usize] = ((k / 7) % 2) as f64;
        r[nadir_sim::outputs::Col::NEES as usize] = if k % 3 == 0 { f64::NAN } else { 1.5 };
        rows.push(r);
    }
    TimeSeries { rows, n_wheels: 3 }
}

/// The streamed writer's footer lists every row group: 20,000 rows in
/// groups of 8,192 are three groups (8,192, 8,192, 3,616) whose row counts
/// sum to the file's; every column chunk's page starts where its metadata
/// says, and the values of each group's `t_s` page are that group's rows.
#[test]
fn parquet_row_groups() {
    let ts = long_series(20_000);
    let mut p = ParquetStreamWriter::new(Vec::new(), 3).unwrap();
    for r in &ts.rows {
        p.write_row(r).unwrap();
    }
    assert_eq!(p.row_groups(), 2, "two full groups written before finish");
    p.finish().unwrap();
    let b = p.into_inner();
    let m = footer(&b);
    assert_eq!(m.field(3).int(), 20_000);
    let groups = m.field(4).list();
    let counts: Vec<i64> = groups.iter().map(|g| g.field(3).int()).collect();
    assert_eq!(counts, [8192, 8192, 3616]);
    let cols: Vec<usize> = (0..N_COLS).filter(|&i| ts.written(i)).collect();
    let n_cols = cols.len();
    let schema = m.field(2).list();
    assert_eq!(schema.len(), n_cols + 1, "root + one leaf per column");
    for (leaf, &c) in schema[1..].iter().zip(&cols) {
        assert_eq!(leaf.field(4).bin(), COLUMNS[c].name.as_bytes());
    }
    let mut first_row = 0usize;
    for g in groups {
        let chunks = g.field(1).list();
        assert_eq!(chunks.len(), n_cols);
        let mut sum = 0;
        for ch in chunks {
            let meta = ch.field(3);
            assert_eq!(meta.field(5).int(), g.field(3).int(), "num_values");
            assert_eq!(meta.field(9).int(), ch.field(2).int(), "page offset");
            sum += meta.field(7).int();
        }
        assert_eq!(g.field(2).int(), sum, "total_byte_size");
        // t_s is the first column: its page header, then the values.
        let off = chunks[0].field(3).field(9).int() as usize;
        let mut r = Reader { b: &b[off..], i: 0 };
        let header = r.strukt();
        let n = g.field(3).int() as usize;
        assert_eq!(header.field(5).field(1).int() as usize, n);
        let data = &b[off + r.i..off + r.i + 8 * n];
        for (k, v) in data.chunks(8).enumerate() {
            let t = f64::from_le_bytes(v.try_into().unwrap());
            assert_eq!(t, ((first_row + k) * 10) as f64);
        }
        first_row += n;
    }
    // Stored rows give the same file.
    let mut whole = Vec::new();
    nadir_sim::outputs::parquet::write_parquet(&ts, &mut whole).unwrap();
    assert!(whole == b);
}

/// pyarrow reads `pq` back and every value equals the CSV's.
fn pyarrow_matches_csv(ts: &TimeSeries, pq_bytes: Vec<u8>, name: &str, groups: usize) {
    let dir = std::env::temp_dir().join(format!("nadir-pq-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (pq, csv) = (dir.join("t.parquet"), dir.join("t.csv"));
    std::fs::write(&pq, pq_bytes).unwrap();
    let mut c = Vec::new();
    ts.write_csv(&mut c).unwrap();
    std::fs::write(&csv, c).unwrap();
    let script = r#"
import sys, csv, math, pyarrow.parquet as pq
f = pq.ParquetFile(sys.argv[1])
assert f.metadata.num_row_groups == int(sys.argv[3]), f.metadata.num_row_groups
t = f.read(); rows = list(csv.reader(open(sys.argv[2]))); hdr = rows[0]
assert hdr == t.column_names, (hdr, t.column_names)
assert t.num_rows == len(rows) - 1
for j, name in enumerate(hdr):
    col = t.column(name).to_pylist()
    for i, r in enumerate(rows[1:]):
        a, b = float(r[j]), float(col[i])
        assert (math.isnan(a) and math.isnan(b)) or a == b, (name, i, a, b)
print("ok")
"#;
    let o = std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&pq)
        .arg(&csv)
        .arg(groups.to_string())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Independent oracle: pyarrow reads the file back (run with `--ignored`;
/// needs `python3 -c "import pyarrow"`).
#[test]
#[ignore = "needs python3 with pyarrow"]
fn val_pyarrow_reads_parquet() {
    let ts = small_series();
    let mut b = Vec::new();
    nadir_sim::outputs::parquet::write_parquet(&ts, &mut b).unwrap();
    pyarrow_matches_csv(&ts, b, "small", 1);
}

/// The same for a multi-row-group file (20,000 rows in groups of 8,192,
/// and 2,500 rows in groups of 1,000).
#[test]
#[ignore = "needs python3 with pyarrow"]
fn val_pyarrow_reads_row_groups() {
    let ts = long_series(20_000);
    let mut b = Vec::new();
    nadir_sim::outputs::parquet::write_parquet(&ts, &mut b).unwrap();
    pyarrow_matches_csv(&ts, b, "long", 3);
    let ts = long_series(2_500);
    let mut p = ParquetStreamWriter::with_rows_per_group(Vec::new(), 3, 1000).unwrap();
    for r in &ts.rows {
        p.write_row(r).unwrap();
    }
    p.finish().unwrap();
    pyarrow_matches_csv(&ts, p.into_inner(), "short-groups", 3);
}

/// The previous formatting through `core::fmt` (the oracle for `write_f64`).
fn core_fmt(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `write_f64` (ryu digits, own layout) gives core's text: random bit
/// patterns over the whole double range, values near every power of ten
/// (layout switch-overs at 1e-4 and 1e15, ryu's own at 1e-5 and 1e16),
/// integers, short decimals and the typical CSV magnitudes. The one allowed
/// difference: when the double lies exactly halfway between two shortest
/// decimals (its exact expansion ends in 5 one digit further), ryu rounds the
/// last digit to even and core rounds it up; both texts then have the same
/// length, differ by one in the last digit and parse back to the same double.
/// Such ties need a short exact expansion, so they are rare (counted below).
#[test]
fn write_f64_matches_core_fmt() {
    let f = |v: f64| {
        let mut b = Vec::new();
        write_f64(&mut b, v).unwrap();
        String::from_utf8(b).unwrap()
    };
    let mut vals = vec![
        0.0,
        -0.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        f64::MIN,
        f64::EPSILON,
        1.0,
        -1.0,
        0.1,
        1e-4,
        1e15,
        9.999999999999999e-5,
        999999999999999.9,
        123456789012345680.0,
        0.30000000000000004,
    ];
    let mut z = 0x1234_5678_9abc_def0u64;
    let mut next = || {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut x = z;
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        x ^ (x >> 31)
    };
    for _ in 0..300_000 {
        vals.push(f64::from_bits(next()));
    }
    for e in -30..=30 {
        let p = 10f64.powi(e);
        for m in [1.0, 1.5, 2.0, 9.99, 9.999999999999998, 3.7] {
            let x = m * p;
            vals.extend([
                x,
                -x,
                f64::from_bits(x.to_bits() + 1),
                f64::from_bits(x.to_bits() - 1),
            ]);
        }
    }
    for k in 0..20_000 {
        let u = (next() >> 11) as f64 / (1u64 << 53) as f64;
        vals.push((u - 0.5) * 10f64.powf(-20.0 + 40.0 * k as f64 / 20_000.0));
        vals.push(k as f64);
        vals.push(k as f64 * 0.001);
        vals.push(7.0e6 + k as f64 * 0.125);
    }
    let (mut ties, n) = (0usize, vals.len());
    for v in vals {
        let (ours, core) = (f(v), core_fmt(v));
        if ours == core {
            continue;
        }
        // Same length, one differing byte, which is the mantissa's last digit
        // (followed by nothing or the exponent): even in ours, one more in core's.
        let (a, b) = (ours.as_bytes(), core.as_bytes());
        let same_but_last = a.len() == b.len() && {
            let i = a.iter().zip(b).position(|(x, y)| x != y).unwrap();
            a[i + 1..] == b[i + 1..]
                && (i + 1 == a.len() || a[i + 1] == b'e')
                && a[i].is_ascii_digit()
                && (a[i] - b'0').is_multiple_of(2)
                && b[i] == a[i] + 1
        };
        assert!(
            same_but_last && ours.parse::<f64>().unwrap() == v && core.parse::<f64>().unwrap() == v,
            "bits {:#x}: {ours} vs core {core}",
            v.to_bits()
        );
        ties += 1;
    }
    eprintln!("{ties} ties in {n} values");
    assert!(ties * 1000 < n, "{ties} ties in {n}");
}

/// `write_time_ns` against the decimal written out by `format!`.
#[test]
fn write_time_ns_matches_format() {
    let t = |ns: i64| {
        let mut b = Vec::new();
        write_time_ns(&mut b, ns).unwrap();
        String::from_utf8(b).unwrap()
    };
    let oracle = |ns: i64| {
        let sign = if ns < 0 { "-" } else { "" };
        let a = ns.unsigned_abs();
        let (s, f) = (a / 1_000_000_000, a % 1_000_000_000);
        if f == 0 {
            format!("{sign}{s}")
        } else {
            format!("{sign}{s}.{}", format!("{f:09}").trim_end_matches('0'))
        }
    };
    let mut vals = vec![
        0,
        1,
        -1,
        999_999_999,
        1_000_000_000,
        i64::MAX,
        i64::MIN,
        -32_768_000,
    ];
    for k in 0..100_000i64 {
        vals.push(k * 32_768_000);
        vals.push(k * 7_919 - 400_000);
        vals.push(k.wrapping_mul(0x9E37_79B9_7F4A_7C15u64 as i64));
    }
    for v in vals {
        assert_eq!(t(v), oracle(v), "{v}");
    }
}
