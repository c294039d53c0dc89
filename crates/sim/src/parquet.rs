//! A minimal Apache Parquet writer for the time series: one row group, one
//! uncompressed PLAIN-encoded data page (format v1) per column, every column
//! `REQUIRED DOUBLE` (NaN stays NaN) except `mode` and `eclipse`
//! (`REQUIRED INT32`). Metadata in the Thrift compact protocol.
//!
//! Layout: `PAR1`, per column `PageHeader` + values, `FileMetaData`,
//! its length (u32 LE), `PAR1` (Apache Parquet format specification,
//! `parquet.thrift`: `PageHeader` 1 type, 2 uncompressed_page_size,
//! 3 compressed_page_size, 5 data_page_header; `DataPageHeader` 1 num_values,
//! 2 encoding, 3 definition_level_encoding, 4 repetition_level_encoding;
//! `FileMetaData` 1 version, 2 schema, 3 num_rows, 4 row_groups,
//! 6 created_by; `SchemaElement` 1 type, 3 repetition_type, 4 name,
//! 5 num_children; `RowGroup` 1 columns, 2 total_byte_size, 3 num_rows;
//! `ColumnChunk` 2 file_offset, 3 meta_data; `ColumnMetaData` 1 type,
//! 2 encodings, 3 path_in_schema, 4 codec, 5 num_values,
//! 6 total_uncompressed_size, 7 total_compressed_size, 9 data_page_offset).
//!
//! Verified by `crates/sim/tests/outputs.rs::parquet_structure` (magic,
//! footer length, page sizes) and, when pyarrow is installed,
//! `val_pyarrow_reads_parquet` (ignored by default) which reads the file
//! back with an independent implementation and compares every value.

use crate::output::{Col, TimeSeries, COLUMNS, N_COLS};
use std::io::Write;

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

/// Write the time series as Parquet.
pub fn write_parquet<W: Write>(ts: &TimeSeries, w: &mut W) -> std::io::Result<()> {
    let cols: Vec<usize> = (0..N_COLS).filter(|&i| ts.written(i)).collect();
    let n = ts.rows.len();
    let mut out: Vec<u8> = Vec::with_capacity(n * cols.len() * 8 + 64 * cols.len() + 4096);
    out.extend_from_slice(b"PAR1");
    // (offset of the page header, header+data size, data size) per column.
    let mut chunks = Vec::with_capacity(cols.len());
    for &c in &cols {
        let data_len = n * if is_int(c) { 4 } else { 8 };
        let mut h = Enc::new();
        h.i32(1, PAGE_DATA);
        h.i32(2, data_len as i32);
        h.i32(3, data_len as i32);
        h.begin_struct_field(5);
        h.i32(1, n as i32);
        h.i32(2, ENC_PLAIN);
        h.i32(3, ENC_RLE);
        h.i32(4, ENC_RLE);
        h.end_struct();
        h.buf.push(0); // end PageHeader
        let offset = out.len();
        out.extend_from_slice(&h.buf);
        for r in &ts.rows {
            if is_int(c) {
                let v = if r[c].is_finite() { r[c] as i32 } else { 0 };
                out.extend_from_slice(&v.to_le_bytes());
            } else {
                out.extend_from_slice(&r[c].to_le_bytes());
            }
        }
        chunks.push((offset, h.buf.len() + data_len));
    }
    let total: usize = chunks.iter().map(|c| c.1).sum();
    let mut m = Enc::new();
    m.i32(1, 1);
    m.list_header(2, T_STRUCT, cols.len() + 1);
    m.begin_struct_elem();
    m.string(4, "schema");
    m.i32(5, cols.len() as i32);
    m.end_struct();
    for &c in &cols {
        m.begin_struct_elem();
        m.i32(1, if is_int(c) { TYPE_INT32 } else { TYPE_DOUBLE });
        m.i32(3, REQUIRED);
        m.string(4, COLUMNS[c].name);
        m.end_struct();
    }
    m.i64(3, n as i64);
    m.list_header(4, T_STRUCT, 1);
    m.begin_struct_elem();
    m.list_header(1, T_STRUCT, cols.len());
    for (&c, &(offset, size)) in cols.iter().zip(&chunks) {
        m.begin_struct_elem();
        m.i64(2, offset as i64);
        m.begin_struct_field(3);
        m.i32(1, if is_int(c) { TYPE_INT32 } else { TYPE_DOUBLE });
        m.list_header(2, T_I32, 2);
        m.zigzag(ENC_PLAIN as i64);
        m.zigzag(ENC_RLE as i64);
        m.list_header(3, T_BINARY, 1);
        m.varint(COLUMNS[c].name.len() as u64);
        m.buf.extend_from_slice(COLUMNS[c].name.as_bytes());
        m.i32(4, CODEC_UNCOMPRESSED);
        m.i64(5, n as i64);
        m.i64(6, size as i64);
        m.i64(7, size as i64);
        m.i64(9, offset as i64);
        m.end_struct();
        m.end_struct();
    }
    m.i64(2, total as i64);
    m.i64(3, n as i64);
    m.end_struct();
    m.string(6, concat!("nadir ", env!("CARGO_PKG_VERSION")));
    m.buf.push(0); // end FileMetaData
    out.extend_from_slice(&m.buf);
    out.extend_from_slice(&(m.buf.len() as u32).to_le_bytes());
    out.extend_from_slice(b"PAR1");
    w.write_all(&out)
}
