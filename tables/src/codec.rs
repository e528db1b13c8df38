//! Reading and writing table files, and a small append-only record log.
//!
//! This is the only module that names bincode (SPEC §9): replacing bincode with another
//! serde format (postcard, wincode, ...) means changing the private functions `try_encode`
//! and `decode_bounded` here, bumping [`FORMAT_VERSION`], and nothing else.
//!
//! # Table files
//!
//! A 24-byte header followed by the payload (the byte-by-byte layout of the payload is in the
//! crate documentation):
//!
//! | offset | size | content                                               |
//! |-------:|-----:|-------------------------------------------------------|
//! | 0      | 8    | magic bytes `RMCTABLE` ([`MAGIC`])                    |
//! | 8      | 4    | format version, u32 little-endian ([`FORMAT_VERSION`]) |
//! | 12     | 8    | payload length in bytes, u64 little-endian            |
//! | 20     | 4    | CRC32 (IEEE, as `crc32fast`) of the payload, u32 LE   |
//! | 24     | ...  | payload: the bincode encoding of [`ContactTable`]     |
//!
//! [`decode`] checks, in this order: the data holds a whole header, the magic bytes, the
//! version, that the payload length in the header equals the bytes that follow, the CRC,
//! that the payload decodes and that nothing of it is left over, and finally
//! [`ContactTable::validate`]. Each failure has its own [`TableError`] variant.
//!
//! # Bounded memory
//!
//! The declared payload length is compared with the real byte count before anything is
//! allocated. Inside the payload, sequence lengths are only hints: serde pre-allocates at most
//! 1 MiB for a `Vec` and then grows it as elements are actually read, so a length field that
//! claims 2^60 elements fails at the end of the data. Strings are allocated at their declared
//! length before being read, so the decoder's byte limit is chosen per call as the smallest of
//! 64 KiB, 1 MiB, 16 MiB, 256 MiB and 4 GiB that holds the input: a damaged length can make
//! the decoder allocate at most max(64 KiB, 16 x input size) before it fails.
//!
//! # Record logs
//!
//! [`RecordLog`] is an append-only file of serde values used for checkpoints of long sweeps
//! and, written at once by [`RecordLog::write_complete`], for the finished parts of a sharded
//! sweep:
//!
//! | offset | size | content                                                  |
//! |-------:|-----:|----------------------------------------------------------|
//! | 0      | 8    | magic bytes `RMCKPT\0\x01` ([`RECORD_LOG_MAGIC`])        |
//! | 8      | ...  | records, the first one being the header                  |
//!
//! and each record is
//!
//! | offset | size | content                                                         |
//! |-------:|-----:|-----------------------------------------------------------------|
//! | 0      | 4    | payload length n, u32 little-endian                             |
//! | 4      | 4    | CRC32 of the 4 length bytes followed by the payload, u32 LE     |
//! | 8      | n    | payload: [`encode_value`] of the record                         |
//!
//! The CRC covers the length so that a zero-filled tail (left by a crash on some file
//! systems) is not mistaken for empty records.

use std::fs::{self, File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::ByteString;
use crate::{ContactTable, TableError};

/// The first 8 bytes of every table file.
pub const MAGIC: [u8; 8] = *b"RMCTABLE";

/// The format version this build writes, and the newest it reads.
///
/// Version 1: the payload is the bincode 2 encoding (little-endian, fixed-width integers) of
/// [`ContactTable`] as laid out in the crate documentation. Any change to the fields of the
/// types in [`crate::model`] changes the payload and must bump this number.
pub const FORMAT_VERSION: u32 = 1;

/// Size of the table file header (bytes): magic, version, payload length, CRC.
pub const HEADER_LEN: usize = 24;

/// Largest table or record-log file [`read_file`] and [`RecordLog::read`] accept: 4 GiB.
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// The first 8 bytes of every record log.
pub const RECORD_LOG_MAGIC: [u8; 8] = *b"RMCKPT\0\x01";

/// Size of a record's frame header (bytes): length and CRC.
const RECORD_HEADER_LEN: usize = 8;

// ---------------------------------------------------------------------------------------------
// bincode, in one place.

/// Decoder byte limits, smallest first; see "Bounded memory" in the module docs.
const LIMITS: [usize; 5] = [1 << 16, 1 << 20, 1 << 24, 1 << 28, u32::MAX as usize];

/// The bincode configuration: little-endian, fixed-width integers (so the layout is the one
/// documented in the crate docs), at most `LIMIT` bytes decoded.
const fn config<const LIMIT: usize>() -> bincode::config::Configuration<
    bincode::config::LittleEndian,
    bincode::config::Fixint,
    bincode::config::Limit<LIMIT>,
> {
    bincode::config::standard()
        .with_little_endian()
        .with_fixed_int_encoding()
        .with_limit::<LIMIT>()
}

/// Encode `value`; `what` names it in the error message.
fn try_encode<T: Serialize + ?Sized>(value: &T, what: &'static str) -> Result<Vec<u8>, TableError> {
    bincode::serde::encode_to_vec(value, config::<{ LIMITS[4] }>()).map_err(|e| {
        TableError::Encode {
            what,
            message: e.to_string(),
        }
    })
}

/// Decode one value that must use all of `bytes`; `what` names it in error messages.
fn decode_bounded<T: DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T, TableError> {
    let n = bytes.len();
    let decoded = if n <= LIMITS[0] {
        bincode::serde::decode_from_slice(bytes, config::<{ LIMITS[0] }>())
    } else if n <= LIMITS[1] {
        bincode::serde::decode_from_slice(bytes, config::<{ LIMITS[1] }>())
    } else if n <= LIMITS[2] {
        bincode::serde::decode_from_slice(bytes, config::<{ LIMITS[2] }>())
    } else if n <= LIMITS[3] {
        bincode::serde::decode_from_slice(bytes, config::<{ LIMITS[3] }>())
    } else {
        bincode::serde::decode_from_slice(bytes, config::<{ LIMITS[4] }>())
    };
    let (value, used) = decoded.map_err(|e| TableError::Decode {
        what: what.to_string(),
        message: e.to_string(),
    })?;
    if used != n {
        return Err(TableError::Decode {
            what: what.to_string(),
            message: format!("the value ends after {used} of its {n} bytes"),
        });
    }
    Ok(value)
}

// ---------------------------------------------------------------------------------------------
// Generic values (used by contact-precompute for checkpoints and partial files).

/// Encode any serde value with the same encoding as table payloads.
///
/// # Panics
///
/// Only if `T`'s `Serialize` implementation itself fails (for example a sequence of unknown
/// length, or a `PathBuf` that is not UTF-8): a programming error, never a matter of the
/// data's values. [`RecordLog`] reports these as [`TableError::Encode`] instead.
pub fn encode_value<T: Serialize + ?Sized>(value: &T) -> Vec<u8> {
    match try_encode(value, "value") {
        Ok(bytes) => bytes,
        Err(e) => panic!("{e}"),
    }
}

/// Decode a value written by [`encode_value`]; all of `bytes` must be used.
pub fn decode_value<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, TableError> {
    decode_bounded(bytes, "value")
}

// ---------------------------------------------------------------------------------------------
// Table files.

/// Encode a table as the bytes of a table file (header and payload). Deterministic: the same
/// table always gives the same bytes. Does not validate the table; [`write_file`] does.
pub fn encode(table: &ContactTable) -> Vec<u8> {
    // A ContactTable is plain numbers, strings and vectors of known length: encoding cannot
    // fail, whatever the values.
    let payload = encode_value(table);
    let mut bytes = Vec::with_capacity(HEADER_LEN + payload.len());
    bytes.extend_from_slice(&MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    bytes.extend_from_slice(&payload);
    bytes
}

/// Decode and validate the bytes of a table file. Never panics; see the module docs for the
/// order of the checks.
pub fn decode(bytes: &[u8]) -> Result<ContactTable, TableError> {
    let payload = check_header(bytes)?;
    let table: ContactTable = decode_bounded(payload, "table payload")?;
    table.validate()?;
    Ok(table)
}

/// Check the magic bytes and the version of a table file's header (at least
/// [`HEADER_LEN`] bytes) and return the payload length it declares.
fn check_magic_and_version(bytes: &[u8]) -> Result<u64, TableError> {
    if bytes.len() < HEADER_LEN {
        return Err(short_header(bytes));
    }
    if bytes[..8] != MAGIC {
        return Err(bad_magic("contact table", &MAGIC, bytes));
    }
    let version = u32::from_le_bytes(array(&bytes[8..12]));
    if version > FORMAT_VERSION {
        return Err(TableError::NewerVersion {
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    if version == 0 {
        return Err(TableError::ZeroVersion);
    }
    Ok(u64::from_le_bytes(array(&bytes[12..20])))
}

/// Check the header of a table file and return its payload.
fn check_header(bytes: &[u8]) -> Result<&[u8], TableError> {
    let declared = check_magic_and_version(bytes)?;
    let stored_crc = u32::from_le_bytes(array(&bytes[20..24]));
    let payload = &bytes[HEADER_LEN..];
    let available = payload.len() as u64;
    if declared > available {
        return Err(TableError::Truncated {
            detail: format!(
                "header says {declared} payload bytes, file has {available} after the header"
            ),
        });
    }
    if declared < available {
        return Err(TableError::TrailingBytes {
            declared,
            extra: available - declared,
        });
    }
    let computed = crc32fast::hash(payload);
    if computed != stored_crc {
        return Err(TableError::Checksum {
            stored: stored_crc,
            computed,
        });
    }
    Ok(payload)
}

/// The error for data shorter than the header: bad magic if what there is already differs
/// from the magic bytes, truncation otherwise.
fn short_header(bytes: &[u8]) -> TableError {
    let n = bytes.len().min(MAGIC.len());
    if bytes[..n] != MAGIC[..n] {
        return bad_magic("contact table", &MAGIC, bytes);
    }
    TableError::Truncated {
        detail: format!(
            "it has {} bytes, fewer than the {HEADER_LEN}-byte header",
            bytes.len()
        ),
    }
}

fn bad_magic(what: &'static str, expected: &[u8; 8], bytes: &[u8]) -> TableError {
    TableError::BadMagic {
        what,
        expected: ByteString(expected.to_vec()),
        found: ByteString(bytes[..bytes.len().min(8)].to_vec()),
    }
}

/// The first N bytes of `bytes` as an array (callers pass slices of exactly N bytes).
fn array<const N: usize>(bytes: &[u8]) -> [u8; N] {
    let mut a = [0u8; N];
    a.copy_from_slice(&bytes[..N]);
    a
}

/// Validate `table` and write it to `path` atomically: the bytes go to a temporary file of a
/// name unique to this process and call (see [`temporary_path`]) in the same directory, are
/// flushed to disk, and the file is then renamed over `path`, so that `path` always holds
/// either the old table or the complete new one, never a mixture of two writers' bytes.
pub fn write_file(path: impl AsRef<Path>, table: &ContactTable) -> Result<(), TableError> {
    let path = path.as_ref();
    table.validate()?;
    write_atomically(path, &encode(table))
}

/// Read, check and decode a table file (at most [`MAX_FILE_BYTES`]).
///
/// The 24-byte header is read and checked first, and then only the payload length it
/// declares (plus one byte, to detect trailing data): a file that is not a table, or a
/// device such as `/dev/zero`, is refused after 24 bytes.
pub fn read_file(path: impl AsRef<Path>) -> Result<ContactTable, TableError> {
    let path = path.as_ref();
    let bytes = read_table_bytes(path)?;
    decode(&bytes).map_err(|e| e.in_file(path))
}

/// The CRC32 of a table's payload: the checksum its file header records (the encoding is
/// deterministic, so this identifies the table's contents). Simulators record it with their
/// results.
pub fn payload_crc32(table: &ContactTable) -> u32 {
    crc32fast::hash(&encode_value(table))
}

/// A temporary file name next to `path`, unique to this process and call:
/// `.NAME.PID-NANOS-N.tmp`. Two writers of one file never share a temporary file.
pub fn temporary_path(path: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static CALLS: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(
        ".{}-{nanos:09}-{}.tmp",
        std::process::id(),
        CALLS.fetch_add(1, Ordering::Relaxed)
    ));
    path.with_file_name(name)
}

/// Remove the temporary files of `path` ([`temporary_path`]) that processes which no longer
/// run left behind (a writer killed between creating and renaming its temporary file).
/// Returns how many were removed. Where the running processes cannot be listed (no `/proc`),
/// nothing is removed. Call it only while holding the right to write `path` (contact-precompute
/// holds its lock).
pub fn remove_stale_temporaries(path: &Path) -> usize {
    let Some(name) = path.file_name() else {
        return 0;
    };
    let proc_fs = Path::new("/proc/self").exists();
    if !proc_fs {
        return 0;
    }
    let prefix = format!(".{}.", name.to_string_lossy());
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = file
            .strip_prefix(&prefix)
            .and_then(|r| r.strip_suffix(".tmp"))
        else {
            continue;
        };
        // rest is PID-NANOS-N (exactly; a longer name belongs to another file's temporary).
        let fields: Vec<&str> = rest.split('-').collect();
        let [pid, nanos, n] = fields[..] else {
            continue;
        };
        let (Ok(pid), true, true) = (
            pid.parse::<u32>(),
            nanos.bytes().all(|b| b.is_ascii_digit()),
            n.bytes().all(|b| b.is_ascii_digit()),
        ) else {
            continue;
        };
        let alive = pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists();
        if !alive && fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Write `bytes` to a unique temporary file ([`temporary_path`]), fsync, rename to `path`,
/// fsync the directory (where the platform allows). The temporary file is removed if
/// anything fails.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), TableError> {
    if path.is_dir() {
        return Err(TableError::io(
            "write",
            path,
            std::io::Error::other("it is a directory; give a file name"),
        ));
    }
    let tmp = temporary_path(path);
    let result = (|| {
        let mut file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| TableError::io("create", &tmp, e))?;
        file.write_all(bytes)
            .map_err(|e| TableError::io("write", &tmp, e))?;
        file.sync_all()
            .map_err(|e| TableError::io("flush to disk", &tmp, e))?;
        fs::rename(&tmp, path).map_err(|e| TableError::io("rename the temporary file to", path, e))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result?;
    sync_parent_dir(path);
    Ok(())
}

/// Make a rename durable. Best effort: not every platform can open a directory.
fn sync_parent_dir(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Open `path` for reading, refusing a regular file larger than [`MAX_FILE_BYTES`]; also
/// returns the size of a regular file.
fn open_bounded(path: &Path) -> Result<(File, Option<u64>), TableError> {
    let file = File::open(path).map_err(|e| TableError::io("open", path, e))?;
    let meta = file
        .metadata()
        .map_err(|e| TableError::io("inspect", path, e))?;
    if meta.is_dir() {
        return Err(TableError::io(
            "read",
            path,
            std::io::Error::other("it is a directory, not a file"),
        ));
    }
    let size = meta.is_file().then_some(meta.len());
    if let Some(size) = size.filter(|&s| s > MAX_FILE_BYTES) {
        return Err(too_large(path, size));
    }
    Ok((file, size))
}

fn too_large(path: &Path, size: u64) -> TableError {
    TableError::TooLarge {
        path: path.to_path_buf(),
        size,
        limit: MAX_FILE_BYTES,
    }
}

/// Append at most `limit` bytes of `reader` to `bytes`.
fn read_at_most(
    reader: &mut impl Read,
    limit: u64,
    bytes: &mut Vec<u8>,
    path: &Path,
) -> Result<(), TableError> {
    reader
        .take(limit)
        .read_to_end(bytes)
        .map_err(|e| TableError::io("read", path, e))?;
    Ok(())
}

/// The bytes of a table file: the header, then at most the declared payload and one byte
/// more. Errors of the header itself are left to [`decode`], which sees the same bytes.
fn read_table_bytes(path: &Path) -> Result<Vec<u8>, TableError> {
    let (mut file, size) = open_bounded(path)?;
    let mut bytes = Vec::with_capacity(HEADER_LEN);
    read_at_most(&mut file, HEADER_LEN as u64, &mut bytes, path)?;
    let Ok(declared) = check_magic_and_version(&bytes) else {
        return Ok(bytes);
    };
    let want = declared.min(MAX_FILE_BYTES);
    if let Some(size) = size {
        bytes.reserve(want.min(size) as usize);
    }
    read_at_most(&mut file, want.saturating_add(1), &mut bytes, path)?;
    let payload = (bytes.len() - HEADER_LEN) as u64;
    if payload > declared {
        // One byte more than declared was read; a regular file says how many there are.
        let extra = size.map_or(payload - declared, |s| s - HEADER_LEN as u64 - declared);
        return Err(TableError::TrailingBytes { declared, extra }.in_file(path));
    }
    Ok(bytes)
}

/// The bytes of a record log: the magic bytes first, and the rest (at most
/// [`MAX_FILE_BYTES`]) only if they match.
fn read_log_bytes(path: &Path) -> Result<Vec<u8>, TableError> {
    let (mut file, size) = open_bounded(path)?;
    let mut bytes = Vec::with_capacity(size.unwrap_or(0) as usize);
    read_at_most(&mut file, RECORD_LOG_MAGIC.len() as u64, &mut bytes, path)?;
    if bytes[..] != RECORD_LOG_MAGIC[..] {
        return Ok(bytes);
    }
    // `take` also guards against a file that grows while it is read.
    read_at_most(&mut file, MAX_FILE_BYTES, &mut bytes, path)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_large(path, bytes.len() as u64));
    }
    Ok(bytes)
}

// ---------------------------------------------------------------------------------------------
// Record logs.

/// How a record log ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TailStatus {
    /// The log ends with a complete record.
    Complete,
    /// The last record was cut short or damaged (a write interrupted by a kill or a crash)
    /// and was ignored. [`RecordLog::open_append`] removes it.
    DroppedIncomplete {
        /// Where the dropped record starts (byte offset in the file).
        offset: u64,
        /// How many bytes were ignored.
        bytes: u64,
    },
}

/// An append-only file of serde records: one header record of type `H` followed by any
/// number of records of type `R` (the types are chosen when reading). See the module docs for
/// the layout.
///
/// A process killed while appending loses at most the record being written: [`RecordLog::read`]
/// drops an incomplete last record and reports it, and [`RecordLog::open_append`] cuts it off
/// before appending again. Damage anywhere else is an error.
#[derive(Debug)]
pub struct RecordLog {
    file: File,
    path: PathBuf,
    tail: TailStatus,
}

impl RecordLog {
    /// Create (or replace) the log at `path` holding only `header`, atomically, and open it for
    /// appending.
    pub fn create(path: impl AsRef<Path>, header: &impl Serialize) -> Result<Self, TableError> {
        let path = path.as_ref();
        let mut bytes = RECORD_LOG_MAGIC.to_vec();
        bytes.extend_from_slice(&frame(header)?);
        write_atomically(path, &bytes)?;
        Self::open_for_append(path, TailStatus::Complete)
    }

    /// Write a whole log at once, atomically: `header`, then `records` in the order given.
    /// The bytes depend only on the values (the same header and records always give the same
    /// file), and `path` holds either its old content or the complete new log, never a part
    /// of it. contact-precompute writes finished shard parts this way.
    pub fn write_complete<R: Serialize>(
        path: impl AsRef<Path>,
        header: &impl Serialize,
        records: &[R],
    ) -> Result<(), TableError> {
        write_atomically(path.as_ref(), &Self::encode(header, records)?)
    }

    /// Open an existing log for appending, first cutting off an incomplete last record.
    /// Record types are not checked here; [`RecordLog::read`] checks them.
    pub fn open_append(path: impl AsRef<Path>) -> Result<Self, TableError> {
        let path = path.as_ref();
        let bytes = read_log_bytes(path)?;
        let scan = scan_log(&bytes).map_err(|e| e.in_file(path))?;
        if scan.tail != TailStatus::Complete {
            let file = OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(|e| TableError::io("open for writing", path, e))?;
            file.set_len(scan.valid_len as u64)
                .map_err(|e| TableError::io("truncate the damaged tail of", path, e))?;
            file.sync_all()
                .map_err(|e| TableError::io("flush to disk", path, e))?;
        }
        Self::open_for_append(path, scan.tail)
    }

    fn open_for_append(path: &Path, tail: TailStatus) -> Result<Self, TableError> {
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| TableError::io("open for appending", path, e))?;
        Ok(RecordLog {
            file,
            path: path.to_path_buf(),
            tail,
        })
    }

    /// Append one record. It is written with a single write call and handed to the OS before
    /// this returns, so a killed process loses at most this record; call [`RecordLog::sync`]
    /// as well to survive a power cut.
    pub fn append(&mut self, record: &impl Serialize) -> Result<(), TableError> {
        let bytes = frame(record)?;
        self.file
            .write_all(&bytes)
            .map_err(|e| TableError::io("append to", &self.path, e))?;
        self.file
            .flush()
            .map_err(|e| TableError::io("flush", &self.path, e))
    }

    /// Flush everything appended so far to the disk (fsync).
    pub fn sync(&mut self) -> Result<(), TableError> {
        self.file
            .sync_data()
            .map_err(|e| TableError::io("flush to disk", &self.path, e))
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// How the log ended when it was opened: [`TailStatus::DroppedIncomplete`] if
    /// [`RecordLog::open_append`] cut off an incomplete record.
    pub fn tail_status(&self) -> TailStatus {
        self.tail
    }

    /// Read a whole log: its header, its records, and whether an incomplete last record was
    /// dropped.
    pub fn read<H: DeserializeOwned, R: DeserializeOwned>(
        path: impl AsRef<Path>,
    ) -> Result<(H, Vec<R>, TailStatus), TableError> {
        let path = path.as_ref();
        let bytes = read_log_bytes(path)?;
        decode_log(&bytes).map_err(|e| e.in_file(path))
    }

    /// [`RecordLog::read`] of a log held in memory (the bytes of a whole file).
    pub fn decode<H: DeserializeOwned, R: DeserializeOwned>(
        bytes: &[u8],
    ) -> Result<(H, Vec<R>, TailStatus), TableError> {
        decode_log(bytes)
    }

    /// The bytes of a log holding `header` and `records`, as [`RecordLog::write_complete`]
    /// writes them.
    pub fn encode<R: Serialize>(
        header: &impl Serialize,
        records: &[R],
    ) -> Result<Vec<u8>, TableError> {
        let mut bytes = RECORD_LOG_MAGIC.to_vec();
        bytes.extend_from_slice(&frame(header)?);
        for record in records {
            bytes.extend_from_slice(&frame(record)?);
        }
        Ok(bytes)
    }
}

/// Decode the records of a log held in memory.
fn decode_log<H: DeserializeOwned, R: DeserializeOwned>(
    bytes: &[u8],
) -> Result<(H, Vec<R>, TailStatus), TableError> {
    let scan = scan_log(bytes)?;
    let (first, rest) = scan
        .records
        .split_first()
        .ok_or(TableError::LogHeaderMissing)?;
    let header = decode_bounded(first.payload, "record-log header")?;
    let records = rest
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let what = format!("record {} (at byte {})", i + 1, r.offset);
            decode_bounded(r.payload, &what)
        })
        .collect::<Result<Vec<R>, _>>()?;
    Ok((header, records, scan.tail))
}

/// `[len][crc][payload]` for one record.
fn frame(value: &(impl Serialize + ?Sized)) -> Result<Vec<u8>, TableError> {
    let payload = try_encode(value, "record")?;
    let len = u32::try_from(payload.len()).map_err(|_| TableError::Encode {
        what: "record",
        message: format!(
            "it takes {} bytes, more than the 4 GiB a record can hold",
            payload.len()
        ),
    })?;
    let len_bytes = len.to_le_bytes();
    let mut bytes = Vec::with_capacity(RECORD_HEADER_LEN + payload.len());
    bytes.extend_from_slice(&len_bytes);
    bytes.extend_from_slice(&record_crc(len_bytes, &payload).to_le_bytes());
    bytes.extend_from_slice(&payload);
    Ok(bytes)
}

fn record_crc(len_bytes: [u8; 4], payload: &[u8]) -> u32 {
    let mut hasher = crc32fast::Hasher::new();
    hasher.update(&len_bytes);
    hasher.update(payload);
    hasher.finalize()
}

/// One framed record found by [`scan_log`].
struct RawRecord<'a> {
    offset: usize,
    payload: &'a [u8],
}

/// The framing of a log, checked but not decoded.
struct LogScan<'a> {
    records: Vec<RawRecord<'a>>,
    /// Bytes up to the end of the last complete record.
    valid_len: usize,
    tail: TailStatus,
}

/// Check the magic bytes and every record's frame and CRC. An incomplete or damaged last
/// record, or a damaged record followed only by zero bytes, is reported as a dropped tail;
/// a damaged record followed by anything else is an error.
fn scan_log(bytes: &[u8]) -> Result<LogScan<'_>, TableError> {
    let m = RECORD_LOG_MAGIC.len();
    if bytes.len() < m {
        return Err(if RECORD_LOG_MAGIC.starts_with(bytes) {
            TableError::LogHeaderMissing
        } else {
            bad_magic("record log", &RECORD_LOG_MAGIC, bytes)
        });
    }
    if bytes[..m] != RECORD_LOG_MAGIC {
        return Err(bad_magic("record log", &RECORD_LOG_MAGIC, bytes));
    }
    let mut records = Vec::new();
    let mut pos = m;
    let tail = loop {
        match next_record(bytes, pos) {
            Next::End => break TailStatus::Complete,
            Next::Record(record, end) => {
                records.push(record);
                pos = end;
            }
            Next::Incomplete => {
                break TailStatus::DroppedIncomplete {
                    offset: pos as u64,
                    bytes: (bytes.len() - pos) as u64,
                }
            }
            Next::Damaged { detail } => {
                return Err(TableError::LogCorrupt {
                    detail: format!("record {} at byte {pos}: {detail}", records.len()),
                })
            }
        }
    };
    if records.is_empty() {
        return Err(TableError::LogHeaderMissing);
    }
    Ok(LogScan {
        records,
        valid_len: pos,
        tail,
    })
}

/// What [`next_record`] found at a position.
enum Next<'a> {
    /// The end of the data, exactly after a record.
    End,
    /// A complete record, and where the next one starts.
    Record(RawRecord<'a>, usize),
    /// A record that the end of the data cuts short or that an interrupted write damaged.
    Incomplete,
    /// A damaged record followed by other data.
    Damaged { detail: String },
}

fn next_record(bytes: &[u8], pos: usize) -> Next<'_> {
    let rest = &bytes[pos..];
    if rest.is_empty() {
        return Next::End;
    }
    if rest.len() < RECORD_HEADER_LEN {
        return Next::Incomplete;
    }
    let len_bytes: [u8; 4] = array(&rest[..4]);
    let len = u32::from_le_bytes(len_bytes) as usize;
    let stored = u32::from_le_bytes(array(&rest[4..8]));
    let Some(payload) = rest.get(RECORD_HEADER_LEN..RECORD_HEADER_LEN + len) else {
        return Next::Incomplete;
    };
    let computed = record_crc(len_bytes, payload);
    if computed == stored {
        let end = pos + RECORD_HEADER_LEN + len;
        return Next::Record(
            RawRecord {
                offset: pos,
                payload,
            },
            end,
        );
    }
    let is_last = rest.len() == RECORD_HEADER_LEN + len;
    if is_last || rest.iter().all(|&b| b == 0) {
        return Next::Incomplete;
    }
    Next::Damaged {
        detail: format!(
            "checksum {computed:#010x} differs from the recorded {stored:#010x}, and \
             {} more bytes follow it",
            rest.len() - RECORD_HEADER_LEN - len
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{paper_like_table, profile_table, TempDir};
    use proptest::prelude::*;
    use serde::Deserialize;

    fn encoded() -> Vec<u8> {
        encode(&paper_like_table())
    }

    /// Replace the payload of a table file, keeping the header consistent (length and CRC).
    fn with_payload(payload: &[u8]) -> Vec<u8> {
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
        bytes.extend_from_slice(payload);
        bytes
    }

    #[test]
    fn round_trip_is_identity() {
        for table in [paper_like_table(), profile_table()] {
            let decoded = decode(&encode(&table)).expect("decodes");
            assert_eq!(decoded, table);
        }
    }

    #[test]
    fn re_encoding_gives_identical_bytes() {
        let bytes = encoded();
        let again = encode(&decode(&bytes).unwrap());
        assert_eq!(bytes, again);
    }

    #[test]
    fn header_fields_are_where_the_docs_say() {
        let bytes = encoded();
        assert_eq!(&bytes[0..8], b"RMCTABLE");
        assert_eq!(u32::from_le_bytes(array(&bytes[8..12])), FORMAT_VERSION);
        let len = u64::from_le_bytes(array(&bytes[12..20]));
        assert_eq!(len as usize, bytes.len() - HEADER_LEN);
        let crc = u32::from_le_bytes(array(&bytes[20..24]));
        assert_eq!(crc, crc32fast::hash(&bytes[HEADER_LEN..]));
    }

    /// The payload layout of the crate docs, written out by hand.
    fn hand_encode(t: &ContactTable) -> Vec<u8> {
        use crate::model::{SolverKind, WheelSurface};
        let mut b = Vec::new();
        let f = |b: &mut Vec<u8>, v: f64| b.extend_from_slice(&v.to_le_bytes());
        let u32_ = |b: &mut Vec<u8>, v: u32| b.extend_from_slice(&v.to_le_bytes());
        let len = |b: &mut Vec<u8>, n: usize| b.extend_from_slice(&(n as u64).to_le_bytes());
        let fs = |b: &mut Vec<u8>, v: &[f64]| {
            len(b, v.len());
            v.iter().for_each(|&x| f(b, x));
        };
        let text = |b: &mut Vec<u8>, s: &str| {
            len(b, s.len());
            b.extend_from_slice(s.as_bytes());
        };

        let (h, g, s) = (&t.header, &t.header.geometry, &t.header.solver);
        text(&mut b, &h.software_version);
        f(&mut b, g.wheel_radius_m);
        f(&mut b, g.wheel_transverse_radius_m);
        f(&mut b, g.rail_crown_radius_m);
        match &g.surface {
            WheelSurface::Round => u32_(&mut b, 0),
            WheelSurface::FreshFlat { length_m } => {
                u32_(&mut b, 1);
                f(&mut b, *length_m);
            }
            WheelSurface::RoundedFlat { length_m, depth_m } => {
                u32_(&mut b, 2);
                f(&mut b, *length_m);
                f(&mut b, *depth_m);
            }
            WheelSurface::Profile {
                source,
                angles_rad,
                deviation_m,
            } => {
                u32_(&mut b, 3);
                text(&mut b, source);
                fs(&mut b, angles_rad);
                fs(&mut b, deviation_m);
            }
        }
        for m in [&g.wheel_material, &g.rail_material] {
            f(&mut b, m.young_pa);
            f(&mut b, m.poisson);
        }
        u32_(&mut b, if s.solver == SolverKind::Qp { 0 } else { 1 });
        f(&mut b, s.tolerance);
        u32_(&mut b, s.cells_across);
        f(&mut b, s.max_aspect);
        match s.cell_size_override_m {
            None => b.push(0),
            Some([dx, dy]) => {
                b.push(1);
                f(&mut b, dx);
                f(&mut b, dy);
            }
        }
        fs(&mut b, &t.angles_rad);
        fs(&mut b, &t.loads_n);
        len(&mut b, t.angle_fits.len());
        for a in &t.angle_fits {
            for v in [
                a.rigid_drop_m,
                a.rigid_contact_x_m,
                a.k,
                a.gamma,
                a.k_hertz,
                a.fit_residual,
            ] {
                f(&mut b, v);
            }
        }
        len(&mut b, t.cases.len());
        for c in &t.cases {
            for v in [
                c.elastic_approach_m,
                c.total_approach_m,
                c.pressure_centre_x_m,
                c.pressure_centre_y_m,
                c.contact_area_m2,
                c.max_pressure_pa,
            ] {
                f(&mut b, v);
            }
            c.patch_x_m
                .iter()
                .chain(&c.patch_y_m)
                .for_each(|&v| f(&mut b, v));
            u32_(&mut b, c.cells);
            c.cell_size_m.iter().for_each(|&v| f(&mut b, v));
            u32_(&mut b, c.iterations);
            f(&mut b, c.complementarity_violation);
        }
        fs(&mut b, &t.rigid_drop.angles_rad);
        fs(&mut b, &t.rigid_drop.rigid_drop_m);
        f(&mut b, t.round_wheel_hertz_constant);
        b
    }

    #[test]
    fn payload_layout_is_the_documented_one() {
        use crate::model::WheelSurface;
        let mut tables = vec![paper_like_table(), profile_table()];
        for surface in [
            WheelSurface::Round,
            WheelSurface::RoundedFlat {
                length_m: 0.15,
                depth_m: 1e-3,
            },
        ] {
            let mut t = paper_like_table();
            t.header.geometry.surface = surface;
            tables.push(t);
        }
        for t in &tables {
            assert_eq!(encode_value(t), hand_encode(t));
        }
        let t = &tables[0];
        assert_eq!(encode_value(&t.angle_fits[0]).len(), 48);
        assert_eq!(encode_value(&t.cases[0]).len(), 112);
    }

    #[test]
    fn every_truncation_is_an_error() {
        let bytes = encoded();
        for n in 0..bytes.len() {
            let err = decode(&bytes[..n]).expect_err("a prefix must not decode");
            assert!(
                matches!(err, TableError::Truncated { .. }),
                "prefix of {n} bytes: {err}"
            );
        }
    }

    #[test]
    fn truncation_message_gives_byte_counts_and_advice() {
        let bytes = encoded();
        let payload = bytes.len() - HEADER_LEN;
        let msg = decode(&bytes[..HEADER_LEN + 10]).unwrap_err().to_string();
        let want = format!("header says {payload} payload bytes, file has 10 after the header");
        assert!(msg.contains(&want), "{msg}");
        assert!(msg.contains("regenerate it or copy it again"), "{msg}");
    }

    #[test]
    fn flipping_any_byte_is_an_error_of_the_right_kind() {
        let bytes = encoded();
        for i in 0..bytes.len() {
            let mut damaged = bytes.clone();
            damaged[i] ^= 0xFF;
            let err = decode(&damaged).expect_err("a damaged file must not decode");
            let ok = match i {
                0..=7 => matches!(err, TableError::BadMagic { .. }),
                8..=11 => matches!(err, TableError::NewerVersion { .. }),
                12..=19 => matches!(
                    err,
                    TableError::Truncated { .. } | TableError::TrailingBytes { .. }
                ),
                _ => matches!(err, TableError::Checksum { .. }),
            };
            assert!(ok, "byte {i}: {err}");
        }
    }

    #[test]
    fn wrong_magic_says_what_the_file_is_not() {
        let mut bytes = encoded();
        bytes[..8].copy_from_slice(b"PK\x03\x04abcd");
        let msg = decode(&bytes).unwrap_err().to_string();
        assert!(msg.contains("not a railmodal contact table"), "{msg}");
        // Short files that are not tables either are reported as such, not as truncated.
        assert!(matches!(
            decode(b"hello").unwrap_err(),
            TableError::BadMagic { .. }
        ));
    }

    #[test]
    fn newer_and_zero_versions_are_refused() {
        let mut bytes = encoded();
        bytes[8..12].copy_from_slice(&2u32.to_le_bytes());
        let err = decode(&bytes).unwrap_err();
        assert!(matches!(
            err,
            TableError::NewerVersion {
                found: 2,
                supported: 1
            }
        ));
        assert!(err.to_string().contains("upgrade railmodal"));
        bytes[8..12].copy_from_slice(&0u32.to_le_bytes());
        assert!(matches!(decode(&bytes), Err(TableError::ZeroVersion)));
    }

    #[test]
    fn trailing_bytes_are_refused() {
        let mut bytes = encoded();
        bytes.extend_from_slice(&[0; 3]);
        assert!(matches!(
            decode(&bytes),
            Err(TableError::TrailingBytes { extra: 3, .. })
        ));
        // Extra bytes inside the payload (covered by length and CRC) are refused too.
        let mut payload = bytes[HEADER_LEN..bytes.len() - 3].to_vec();
        payload.push(0);
        let err = decode(&with_payload(&payload)).unwrap_err();
        assert!(matches!(err, TableError::Decode { .. }), "{err}");
    }

    #[test]
    fn huge_length_claims_fail_without_allocating() {
        // The payload starts with the length of `software_version`, a u64. Claim 2^60 bytes.
        let mut payload = encode_value(&paper_like_table());
        payload[..8].copy_from_slice(&(1u64 << 60).to_le_bytes());
        let err = decode(&with_payload(&payload)).unwrap_err();
        assert!(matches!(err, TableError::Decode { .. }), "{err}");

        // A Vec<f64> claiming 2^60 elements, at the position of `angles_rad`'s length.
        let table = paper_like_table();
        let before_angles = encode_value(&table.header).len();
        let mut payload = encode_value(&table);
        payload[before_angles..before_angles + 8].copy_from_slice(&(1u64 << 60).to_le_bytes());
        let err = decode(&with_payload(&payload)).unwrap_err();
        assert!(matches!(err, TableError::Decode { .. }), "{err}");

        // The same through the generic decoder.
        let mut bytes = (1u64 << 60).to_le_bytes().to_vec();
        bytes.extend_from_slice(&[0; 64]);
        assert!(decode_value::<Vec<f64>>(&bytes).is_err());
        assert!(decode_value::<String>(&bytes).is_err());
    }

    #[test]
    fn decoder_limit_fits_the_input() {
        // The limits are increasing, and the last one holds the largest file accepted.
        assert!(LIMITS.windows(2).all(|w| w[0] < w[1]));
        assert!(LIMITS[4] as u64 >= MAX_FILE_BYTES - 1);
        // Each limit is at most 16 times the smallest input that selects it.
        for w in LIMITS.windows(2) {
            assert!(w[1] <= 16 * (w[0] + 1));
        }
    }

    #[test]
    fn values_round_trip_and_reject_leftovers() {
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        struct Point {
            i: u32,
            xs: Vec<f64>,
            name: String,
        }
        let p = Point {
            i: 7,
            xs: vec![1.5, -2.0, f64::INFINITY],
            name: "é".into(),
        };
        let bytes = encode_value(&p);
        assert_eq!(decode_value::<Point>(&bytes).unwrap(), p);
        let mut longer = bytes.clone();
        longer.push(1);
        assert!(decode_value::<Point>(&longer).is_err());
        for n in 0..bytes.len() {
            assert!(decode_value::<Point>(&bytes[..n]).is_err(), "prefix {n}");
        }
    }

    #[test]
    fn write_file_then_read_file_round_trips_and_leaves_no_temporary() {
        let dir = TempDir::new("codec-file");
        let path = dir.path().join("t.rmct");
        let table = paper_like_table();
        write_file(&path, &table).unwrap();
        write_file(&path, &table).unwrap(); // replacing an existing file works too
        assert_eq!(read_file(&path).unwrap(), table);
        let names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            names,
            [std::ffi::OsString::from("t.rmct")],
            "no temporary left"
        );
    }

    #[test]
    fn read_file_errors_name_the_file() {
        let dir = TempDir::new("codec-errors");
        let path = dir.path().join("cut.rmct");
        fs::write(&path, &encoded()[..100]).unwrap();
        let err = read_file(&path).unwrap_err();
        assert!(matches!(err.without_path(), TableError::Truncated { .. }));
        assert!(err.to_string().contains("cut.rmct"), "{err}");
        let missing = dir.path().join("missing.rmct");
        let err = read_file(&missing).unwrap_err();
        assert!(matches!(err, TableError::Io { .. }));
        assert!(err.to_string().contains("missing.rmct"), "{err}");
    }

    #[test]
    fn a_device_or_a_huge_length_claim_is_refused_after_the_header() {
        // /dev/zero never ends: the 24 zero bytes of its "header" are not the magic.
        if Path::new("/dev/zero").exists() {
            let err = read_file("/dev/zero").unwrap_err();
            assert!(
                matches!(err.without_path(), TableError::BadMagic { .. }),
                "{err}"
            );
            let err = RecordLog::read::<String, String>("/dev/zero").unwrap_err();
            assert!(
                matches!(err.without_path(), TableError::BadMagic { .. }),
                "{err}"
            );
        }
        // A valid header that claims 2^62 payload bytes, followed by a few: truncated, read
        // without allocating the claim.
        let dir = TempDir::new("codec-claim");
        let path = dir.path().join("claim.rmct");
        let mut bytes = encoded();
        bytes[12..20].copy_from_slice(&(1u64 << 62).to_le_bytes());
        fs::write(&path, &bytes).unwrap();
        let err = read_file(&path).unwrap_err();
        assert!(
            matches!(err.without_path(), TableError::Truncated { .. }),
            "{err}"
        );
        // Trailing bytes of a file are counted exactly.
        let mut bytes = encoded();
        bytes.extend_from_slice(&[7; 5]);
        fs::write(&path, &bytes).unwrap();
        let err = read_file(&path).unwrap_err();
        assert!(
            matches!(
                err.without_path(),
                TableError::TrailingBytes { extra: 5, .. }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("claim.rmct"), "{err}");
    }

    #[test]
    fn temporary_names_are_unique_and_hidden_next_to_the_file() {
        let a = temporary_path(Path::new("dir/t.rmct"));
        let b = temporary_path(Path::new("dir/t.rmct"));
        assert_ne!(a, b);
        assert_eq!(a.parent(), Some(Path::new("dir")));
        let name = a.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with(".t.rmct.") && name.ends_with(".tmp"),
            "{name}"
        );
        assert!(name.contains(&std::process::id().to_string()), "{name}");
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let dir = TempDir::new("codec-stale");
        let path = dir.path().join("t.rmct");
        let live = temporary_path(&path);
        fs::write(&live, b"mine").unwrap();
        // pid 4194305 is above Linux's largest (2^22).
        let dead = dir.path().join(".t.rmct.4194305-000000001-0.tmp");
        fs::write(&dead, b"left by a killed writer").unwrap();
        let other = dir.path().join(".t.rmct.partial.4194305-000000001-0.tmp");
        fs::write(&other, b"another file's").unwrap();
        let removed = remove_stale_temporaries(&path);
        if Path::new("/proc/self").exists() {
            assert_eq!(removed, 1);
            assert!(!dead.exists());
        }
        assert!(live.exists() && other.exists());
    }

    #[test]
    fn payload_crc_is_the_one_in_the_file_header() {
        let bytes = encoded();
        let stored = u32::from_le_bytes(array(&bytes[20..24]));
        assert_eq!(payload_crc32(&paper_like_table()), stored);
    }

    #[test]
    fn write_file_refuses_an_invalid_table() {
        let dir = TempDir::new("codec-invalid");
        let mut table = paper_like_table();
        table.loads_n.reverse();
        let path = dir.path().join("bad.rmct");
        assert!(matches!(
            write_file(&path, &table),
            Err(TableError::Invalid(_))
        ));
        assert!(!path.exists());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
            let _ = decode(&bytes);
            let _ = decode_value::<ContactTable>(&bytes);
            let _ = decode_log::<String, Vec<f64>>(&bytes);
        }

        #[test]
        fn arbitrary_payload_with_a_valid_header_never_panics(
            payload in proptest::collection::vec(any::<u8>(), 0..2048)
        ) {
            prop_assert!(decode(&with_payload(&payload)).is_err());
        }

        #[test]
        fn damaged_payload_with_a_valid_crc_never_panics(
            edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8)
        ) {
            let mut payload = encode_value(&paper_like_table());
            for (index, byte) in edits {
                let i = index.index(payload.len());
                payload[i] = byte;
            }
            // It may even decode, if the edits were harmless; it must not panic.
            let _ = decode(&with_payload(&payload));
        }

        #[test]
        fn log_with_arbitrary_tail_never_panics(tail in proptest::collection::vec(any::<u8>(), 0..256)) {
            let mut bytes = RECORD_LOG_MAGIC.to_vec();
            bytes.extend_from_slice(&frame("header").unwrap());
            bytes.extend_from_slice(&tail);
            let _ = decode_log::<String, u64>(&bytes);
        }
    }

    // ---- record logs

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Header {
        angles: Vec<f64>,
        note: String,
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Case {
        index: u64,
        value: f64,
    }

    fn cases(n: u64) -> Vec<Case> {
        (0..n)
            .map(|i| Case {
                index: i,
                value: i as f64 * 0.5,
            })
            .collect()
    }

    fn header() -> Header {
        Header {
            angles: vec![-0.1, 0.0, 0.1],
            note: "sweep".into(),
        }
    }

    fn write_log(path: &Path, records: &[Case]) {
        let mut log = RecordLog::create(path, &header()).unwrap();
        for r in records {
            log.append(r).unwrap();
        }
        log.sync().unwrap();
    }

    #[test]
    fn record_log_round_trips() {
        let dir = TempDir::new("log-round-trip");
        let path = dir.path().join("ckpt");
        write_log(&path, &cases(5));
        let (h, r, tail) = RecordLog::read::<Header, Case>(&path).unwrap();
        assert_eq!(h, header());
        assert_eq!(r, cases(5));
        assert_eq!(tail, TailStatus::Complete);
        assert_eq!(&fs::read(&path).unwrap()[..8], b"RMCKPT\0\x01");
    }

    #[test]
    fn a_log_written_at_once_equals_one_appended_record_by_record() {
        let dir = TempDir::new("log-complete");
        let (appended, whole) = (dir.path().join("a"), dir.path().join("b"));
        write_log(&appended, &cases(4));
        RecordLog::write_complete(&whole, &header(), &cases(4)).unwrap();
        assert_eq!(fs::read(&appended).unwrap(), fs::read(&whole).unwrap());
        let (h, r, tail) = RecordLog::read::<Header, Case>(&whole).unwrap();
        assert_eq!((h, r, tail), (header(), cases(4), TailStatus::Complete));
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            2,
            "no temporary left"
        );
    }

    #[test]
    fn record_log_survives_every_truncation_of_its_tail() {
        let dir = TempDir::new("log-truncated");
        let path = dir.path().join("ckpt");
        write_log(&path, &cases(3));
        let full = fs::read(&path).unwrap();
        let header_end = 8 + RECORD_HEADER_LEN + encode_value(&header()).len();
        let record_len = RECORD_HEADER_LEN + encode_value(&cases(1)[0]).len();
        for n in header_end..=full.len() {
            fs::write(&path, &full[..n]).unwrap();
            let complete = (n - header_end) / record_len;
            let (h, r, tail) = RecordLog::read::<Header, Case>(&path).unwrap();
            assert_eq!(h, header());
            assert_eq!(r, cases(complete as u64), "cut at {n}");
            let cut = header_end + complete * record_len != n;
            assert_eq!(tail != TailStatus::Complete, cut, "cut at {n}");

            // Reopening cuts the damaged tail off, and appending continues the sequence.
            let mut log = RecordLog::open_append(&path).unwrap();
            assert_eq!(log.tail_status(), tail);
            for c in &cases(4)[complete..] {
                log.append(c).unwrap();
            }
            drop(log);
            let (_, r, tail) = RecordLog::read::<Header, Case>(&path).unwrap();
            assert_eq!(r, cases(4), "cut at {n}");
            assert_eq!(tail, TailStatus::Complete);
        }
    }

    #[test]
    fn record_log_drops_a_zero_filled_tail() {
        let dir = TempDir::new("log-zeros");
        let path = dir.path().join("ckpt");
        write_log(&path, &cases(2));
        let mut bytes = fs::read(&path).unwrap();
        bytes.extend_from_slice(&[0; 100]);
        fs::write(&path, &bytes).unwrap();
        let (_, r, tail) = RecordLog::read::<Header, Case>(&path).unwrap();
        assert_eq!(r, cases(2));
        assert!(matches!(
            tail,
            TailStatus::DroppedIncomplete { bytes: 100, .. }
        ));
    }

    #[test]
    fn record_log_corruption_in_the_middle_is_an_error() {
        let dir = TempDir::new("log-corrupt");
        let path = dir.path().join("ckpt");
        write_log(&path, &cases(3));
        let mut bytes = fs::read(&path).unwrap();
        let header_end = 8 + RECORD_HEADER_LEN + encode_value(&header()).len();
        bytes[header_end + RECORD_HEADER_LEN] ^= 1; // first payload byte of record 1
        fs::write(&path, &bytes).unwrap();
        let err = RecordLog::read::<Header, Case>(&path).unwrap_err();
        assert!(
            matches!(err.without_path(), TableError::LogCorrupt { .. }),
            "{err}"
        );
        assert!(RecordLog::open_append(&path).is_err());
    }

    #[test]
    fn record_log_errors_for_wrong_files_and_types() {
        let dir = TempDir::new("log-wrong");
        let table = dir.path().join("table.rmct");
        write_file(&table, &paper_like_table()).unwrap();
        let err = RecordLog::read::<Header, Case>(&table).unwrap_err();
        assert!(
            err.to_string().contains("not a railmodal record log"),
            "{err}"
        );

        let path = dir.path().join("ckpt");
        write_log(&path, &cases(1));
        let err = RecordLog::read::<Header, String>(&path).unwrap_err();
        assert!(
            matches!(err.without_path(), TableError::Decode { .. }),
            "{err}"
        );

        // Stopped while the header record was being written (create() writes atomically,
        // so this needs a crash of the file system or a copy cut short).
        let full = fs::read(&path).unwrap();
        for n in [5, 8, 12, 20] {
            fs::write(&path, &full[..n]).unwrap();
            let err = RecordLog::read::<Header, Case>(&path).unwrap_err();
            assert!(
                matches!(err.without_path(), TableError::LogHeaderMissing),
                "{n}: {err}"
            );
        }
    }
}
