//! A minimal Apache Parquet writer for the time series, streamed: rows are
//! buffered a row group at a time ([`ROWS_PER_GROUP`] rows, 8,192 by
//! default: about 4.8 MB) and each full group is written out at once, so the
//! writer's memory does not grow with the run. Every column is
//! `REQUIRED DOUBLE` (NaN stays NaN) except `mode` and `eclipse`
//! (`REQUIRED INT32`); each row group holds one column chunk per column, each
//! chunk one uncompressed PLAIN-encoded data page (format v1). Metadata in
//! the Thrift compact protocol; the footer, written by
//! [`ParquetStreamWriter::finish`](crate::outputs::RecordSink::finish),
//! lists every row group (its column chunks' offsets and sizes, its row
//! count) and the total row count.
//!
//! Layout: `PAR1`, per row group per column `PageHeader` + values,
//! `FileMetaData`, its length (u32 LE), `PAR1` (Apache Parquet format
//! specification, `parquet.thrift`: `PageHeader` 1 type,
//! 2 uncompressed_page_size, 3 compressed_page_size, 5 data_page_header;
//! `DataPageHeader` 1 num_values, 2 encoding, 3 definition_level_encoding,
//! 4 repetition_level_encoding; `FileMetaData` 1 version, 2 schema,
//! 3 num_rows, 4 row_groups, 6 created_by; `SchemaElement` 1 type,
//! 3 repetition_type, 4 name, 5 num_children; `RowGroup` 1 columns,
//! 2 total_byte_size, 3 num_rows; `ColumnChunk` 2 file_offset, 3 meta_data;
//! `ColumnMetaData` 1 type, 2 encodings, 3 path_in_schema, 4 codec,
//! 5 num_values, 6 total_uncompressed_size, 7 total_compressed_size,
//! 9 data_page_offset).
//!
//! Invariants: a file is valid only once finished (a writer dropped
//! unfinished leaves no footer); the row groups hold every row written, in
//! order, all but the last exactly `rows_per_group` rows; [`write_parquet`]
//! is this writer over stored rows.
//!
//! Verified by `crates/sim/tests/outputs.rs::parquet_structure` and
//! `parquet_row_groups` (magic, footer length, row-group count and row
//! counts read back from the footer, values at their page offsets) and, when
//! pyarrow is installed, `val_pyarrow_reads_parquet` and
//! `val_pyarrow_reads_row_groups` (ignored by default), which read the files
//! back with an independent implementation and compare every value.

use crate::outputs::{Col, RecordSink, Row, TimeSeries, COLUMNS, N_COLS};
use std::io::{self, Write};

// Thrift compact-protocol type ids.
const T_I32: u8 = 5;
const T_I64: u8 = 6;
const T_BINARY: u8 = 8;
const T_LIST: u8 = 9;
const T_STRUCT: u8 = 12;

// Parquet enums.
const TYPE_INT32: i32 = 1;
const TYPE_DOUBLE: i32 = 5;
const REQUIRED: i32 = 0;
const ENC_PLAIN: i32 = 0;
const ENC_RLE: i32 = 3;
const CODEC_UNCOMPRESSED: i32 = 0;
const PAGE_DATA: i32 = 0;

/// Thrift compact-protocol encoder (the subset Parquet metadata needs).
struct Enc {
    buf: Vec<u8>,
    last: Vec<i16>,
}

impl Enc {
    fn new() -> Self {
        Enc {
            buf: Vec::new(),
            last: vec![0],
        }
    }
    fn varint(&mut self, mut v: u64) {
        loop {
            let b = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                self.buf.push(b);
                return;
            }
            self.buf.push(b | 0x80);
        }
    }
    fn zigzag(&mut self, v: i64) {
        self.varint(((v << 1) ^ (v >> 63)) as u64);
    }
    fn field(&mut self, id: i16, ty: u8) {
        let last = self.last.last().copied().unwrap_or(0);
        let delta = id - last;
        if (1..=15).contains(&delta) {
            self.buf.push(((delta as u8) << 4) | ty);
        } else {
            self.buf.push(ty);
            self.zigzag(id as i64);
        }
        if let Some(l) = self.last.last_mut() {
            *l = id;
        }
    }
    fn i32(&mut self, id: i16, v: i32) {
        self.field(id, T_I32);
        self.zigzag(v as i64);
    }
    fn i64(&mut self, id: i16, v: i64) {
        self.field(id, T_I64);
        self.zigzag(v);
    }
    fn string(&mut self, id: i16, s: &str) {
        self.field(id, T_BINARY);
        self.varint(s.len() as u64);
        self.buf.extend_from_slice(s.as_bytes());
    }
    fn list_header(&mut self, id: i16, elem: u8, n: usize) {
        self.field(id, T_LIST);
        if n < 15 {
            self.buf.push(((n as u8) << 4) | elem);
        } else {
            self.buf.push(0xf0 | elem);
            self.varint(n as u64);
        }
    }
    fn begin_struct_field(&mut self, id: i16) {
        self.field(id, T_STRUCT);
        self.last.push(0);
    }
    /// Start a struct that is a list element (no field header).
    fn begin_struct_elem(&mut self) {
        self.last.push(0);
    }
    fn end_struct(&mut self) {
        self.buf.push(0);
        self.last.pop();
    }
}

fn is_int(i: usize) -> bool {
    i == Col::MODE as usize || i == Col::ECLIPSE as usize
}

/// Parquet physical type of column `c`.
fn physical_type(c: usize) -> i32 {
    if is_int(c) {
        TYPE_INT32
    } else {
        TYPE_DOUBLE
    }
}

/// Rows per row group of the streamed file.
pub const ROWS_PER_GROUP: usize = 8192;

/// Where one column chunk of a row group lies: offset of its page header,
/// header + data size.
#[derive(Clone, Copy, Debug)]
struct Chunk {
    offset: u64,
    size: usize,
}

/// One written row group.
#[derive(Clone, Debug)]
struct Group {
    num_rows: usize,
    chunks: Vec<Chunk>,
}

/// Writes `timeseries.parquet` a row at a time (module doc): `PAR1` when
/// created, a row group every `rows_per_group` rows, the last group and
/// the footer at [`RecordSink::finish`].
#[derive(Debug)]
pub struct ParquetStreamWriter<W: Write> {
    w: W,
    /// The columns written (the wheel columns of the wheels that exist).
    cols: Vec<usize>,
    rows_per_group: usize,
    /// The current row group's rows.
    rows: Vec<Row>,
    /// One column chunk's bytes (reused).
    chunk: Vec<u8>,
    /// Bytes written so far.
    pos: u64,
    groups: Vec<Group>,
    finished: bool,
}

impl<W: Write> ParquetStreamWriter<W> {
    /// A file for a run with `n_wheels` wheels, [`ROWS_PER_GROUP`] rows per group.
    pub fn new(w: W, n_wheels: usize) -> io::Result<Self> {
        Self::with_rows_per_group(w, n_wheels, ROWS_PER_GROUP)
    }

    /// A file with `rows_per_group` (≥ 1) rows per row group.
    pub fn with_rows_per_group(
        mut w: W,
        n_wheels: usize,
        rows_per_group: usize,
    ) -> io::Result<Self> {
        let rows_per_group = rows_per_group.max(1);
        let probe = TimeSeries {
            rows: Vec::new(),
            n_wheels,
        };
        let cols: Vec<usize> = (0..N_COLS).filter(|&i| probe.written(i)).collect();
        w.write_all(b"PAR1")?;
        Ok(ParquetStreamWriter {
            w,
            cols,
            rows_per_group,
            rows: Vec::with_capacity(rows_per_group),
            chunk: Vec::with_capacity(rows_per_group * 8 + 64),
            pos: 4,
            groups: Vec::new(),
            finished: false,
        })
    }

    /// Buffer one row; a full row group is written out.
    pub fn write_row(&mut self, r: &Row) -> io::Result<()> {
        self.rows.push(*r);
        if self.rows.len() >= self.rows_per_group {
            self.write_group()?;
        }
        Ok(())
    }

    /// Row groups written so far.
    pub fn row_groups(&self) -> usize {
        self.groups.len()
    }

    /// The writer (after [`RecordSink::finish`], the complete file).
    pub fn into_inner(self) -> W {
        self.w
    }

    /// The buffered rows as a row group: per column, a data page header
    /// and the values.
    fn write_group(&mut self) -> io::Result<()> {
        let n = self.rows.len();
        if n == 0 {
            return Ok(());
        }
        let mut chunks = Vec::with_capacity(self.cols.len());
        for k in 0..self.cols.len() {
            let c = self.cols[k];
            self.fill_chunk(c);
            chunks.push(Chunk {
                offset: self.pos,
                size: self.chunk.len(),
            });
            self.w.write_all(&self.chunk)?;
            self.pos += self.chunk.len() as u64;
        }
        self.groups.push(Group {
            num_rows: n,
            chunks,
        });
        self.rows.clear();
        Ok(())
    }

    /// Column `c` of the buffered rows into `self.chunk`: page header, values.
    fn fill_chunk(&mut self, c: usize) {
        let n = self.rows.len();
        let data_len = n * if is_int(c) { 4 } else { 8 };
        let out = &mut self.chunk;
        out.clear();
        out.extend_from_slice(&page_header(n, data_len));
        for r in &self.rows {
            if is_int(c) {
                let v = if r[c].is_finite() { r[c] as i32 } else { 0 };
                out.extend_from_slice(&v.to_le_bytes());
            } else {
                out.extend_from_slice(&r[c].to_le_bytes());
            }
        }
    }

    /// `FileMetaData`: the schema, every row group, the row count.
    fn footer(&self) -> Vec<u8> {
        let total: usize = self.groups.iter().map(|g| g.num_rows).sum();
        let mut m = Enc::new();
        m.i32(1, 1);
        schema(&mut m, &self.cols);
        m.i64(3, total as i64);
        m.list_header(4, T_STRUCT, self.groups.len());
        for g in &self.groups {
            row_group(&mut m, &self.cols, g);
        }
        m.string(6, concat!("nadir ", env!("CARGO_PKG_VERSION")));
        m.buf.push(0); // end FileMetaData
        m.buf
    }
}

/// A data page header (PLAIN values, RLE level encodings, no levels: every
/// column is REQUIRED and flat).
fn page_header(num_values: usize, data_len: usize) -> Vec<u8> {
    let mut h = Enc::new();
    h.i32(1, PAGE_DATA);
    h.i32(2, data_len as i32);
    h.i32(3, data_len as i32);
    h.begin_struct_field(5);
    h.i32(1, num_values as i32);
    h.i32(2, ENC_PLAIN);
    h.i32(3, ENC_RLE);
    h.i32(4, ENC_RLE);
    h.end_struct();
    h.buf.push(0); // end PageHeader
    h.buf
}

/// `FileMetaData.schema`: the root, then one REQUIRED leaf per column.
fn schema(m: &mut Enc, cols: &[usize]) {
    m.list_header(2, T_STRUCT, cols.len() + 1);
    m.begin_struct_elem();
    m.string(4, "schema");
    m.i32(5, cols.len() as i32);
    m.end_struct();
    for &c in cols {
        m.begin_struct_elem();
        m.i32(1, physical_type(c));
        m.i32(3, REQUIRED);
        m.string(4, COLUMNS[c].name);
        m.end_struct();
    }
}

/// One `RowGroup`: its column chunks, byte size and row count.
fn row_group(m: &mut Enc, cols: &[usize], g: &Group) {
    m.begin_struct_elem();
    m.list_header(1, T_STRUCT, cols.len());
    for (&c, ch) in cols.iter().zip(&g.chunks) {
        column_chunk(m, c, ch, g.num_rows);
    }
    let total: usize = g.chunks.iter().map(|c| c.size).sum();
    m.i64(2, total as i64);
    m.i64(3, g.num_rows as i64);
    m.end_struct();
}

/// One `ColumnChunk` with its `ColumnMetaData`.
fn column_chunk(m: &mut Enc, c: usize, ch: &Chunk, num_rows: usize) {
    m.begin_struct_elem();
    m.i64(2, ch.offset as i64);
    m.begin_struct_field(3);
    m.i32(1, physical_type(c));
    m.list_header(2, T_I32, 2);
    m.zigzag(ENC_PLAIN as i64);
    m.zigzag(ENC_RLE as i64);
    m.list_header(3, T_BINARY, 1);
    m.varint(COLUMNS[c].name.len() as u64);
    m.buf.extend_from_slice(COLUMNS[c].name.as_bytes());
    m.i32(4, CODEC_UNCOMPRESSED);
    m.i64(5, num_rows as i64);
    m.i64(6, ch.size as i64);
    m.i64(7, ch.size as i64);
    m.i64(9, ch.offset as i64);
    m.end_struct();
    m.end_struct();
}

impl<W: Write> RecordSink for ParquetStreamWriter<W> {
    fn row(&mut self, row: &Row) -> io::Result<()> {
        self.write_row(row)
    }
    /// The last row group, the footer, its length and `PAR1`; flushes.
    /// A second call does nothing.
    fn finish(&mut self) -> io::Result<()> {
        if self.finished {
            return Ok(());
        }
        self.write_group()?;
        let f = self.footer();
        self.w.write_all(&f)?;
        self.w.write_all(&(f.len() as u32).to_le_bytes())?;
        self.w.write_all(b"PAR1")?;
        self.pos += f.len() as u64 + 8;
        self.finished = true;
        self.w.flush()
    }
}

/// Write stored rows as Parquet ([`ParquetStreamWriter`] over them,
/// [`ROWS_PER_GROUP`] rows per group).
pub fn write_parquet<W: Write>(ts: &TimeSeries, w: &mut W) -> io::Result<()> {
    let mut p = ParquetStreamWriter::new(w, ts.n_wheels)?;
    for r in &ts.rows {
        p.write_row(r)?;
    }
    p.finish()
}
