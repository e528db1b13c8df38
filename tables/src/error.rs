//! The one error type of the crate.
//!
//! Every message says what was wrong and what to do about it, so that a command-line tool can
//! print it as it is. Inner errors (from the OS, bincode, csv, npyz or serde_json) are part of
//! the message rather than a separate `source()`, so that printing the error once shows
//! everything without repeating it.

use std::fmt;
use std::path::{Path, PathBuf};

/// Everything that can go wrong reading, writing, checking or interpolating a contact table.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The operating system refused a file operation.
    #[error("cannot {action} {}: {error}", path.display())]
    Io {
        /// What was being done, e.g. "read" or "create".
        action: &'static str,
        /// The file or directory concerned.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },

    /// An error while decoding or checking the contents of a named file.
    #[error("{}: {error}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What was wrong with its contents.
        error: Box<TableError>,
    },

    /// The file is larger than any table or record log this crate will read.
    #[error(
        "refusing to read {}: it has {size} bytes, more than the {limit}-byte limit for \
         railmodal tables and checkpoints; check that the path names a table",
        path.display()
    )]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size (bytes).
        size: u64,
        /// The largest size accepted (bytes).
        limit: u64,
    },

    /// The data does not begin with the expected magic bytes.
    #[error(
        "this is not a railmodal {what}: it should begin with the bytes {expected:?} but begins \
         with {found:?}; check the file name"
    )]
    BadMagic {
        /// What was expected, e.g. "contact table".
        what: &'static str,
        /// The expected magic bytes, shown as a byte string.
        expected: ByteString,
        /// The first bytes actually found.
        found: ByteString,
    },

    /// The table was written in a newer format than this software reads.
    #[error(
        "table format version {found} is newer than this railmodal supports (up to version \
         {supported}); upgrade railmodal to read it"
    )]
    NewerVersion {
        /// Version in the file.
        found: u32,
        /// Newest version this build reads.
        supported: u32,
    },

    /// The header's format version is 0, which was never written.
    #[error("table format version 0 does not exist: the file header is damaged; regenerate the table or copy it again")]
    ZeroVersion,

    /// The data ends before the header, or before the payload the header announces.
    #[error(
        "table file truncated: {detail}; the file was cut short (interrupted copy or write?) \
         — regenerate it or copy it again"
    )]
    Truncated {
        /// What is missing, with byte counts.
        detail: String,
    },

    /// There are more bytes after the payload than the header announces.
    #[error(
        "table file has {extra} unexpected bytes after its {declared}-byte payload: something \
         was appended to it or its header is damaged — regenerate it or copy it again"
    )]
    TrailingBytes {
        /// Payload length declared by the header (bytes).
        declared: u64,
        /// Bytes beyond the declared payload.
        extra: u64,
    },

    /// The payload's CRC32 differs from the one stored in the header.
    #[error(
        "table file is damaged: its payload checksum is {computed:#010x} but the header \
         recorded {stored:#010x} (corrupted on disk or in transfer) — regenerate it or copy it \
         again"
    )]
    Checksum {
        /// CRC32 stored in the header.
        stored: u32,
        /// CRC32 of the payload as read.
        computed: u32,
    },

    /// The payload (or a record) has a valid checksum but cannot be decoded.
    #[error(
        "cannot decode the {what}: {message}; its checksum is correct, so it was written by \
         software with an incompatible layout of the same format version — regenerate it with \
         this version"
    )]
    Decode {
        /// What was being decoded, e.g. "table payload" or "record 3".
        what: String,
        /// The decoder's message.
        message: String,
    },

    /// A value could not be encoded (only for types whose `Serialize` can fail).
    #[error("cannot encode the {what}: {message}")]
    Encode {
        /// What was being encoded.
        what: &'static str,
        /// The encoder's message.
        message: String,
    },

    /// A record log is damaged somewhere other than at its end.
    #[error(
        "record log damaged: {detail}; this is not an interrupted write but corruption of data \
         already written — delete the file and start again"
    )]
    LogCorrupt {
        /// Which record, where, and how.
        detail: String,
    },

    /// A record log has no complete header record.
    #[error(
        "record log has no complete header record (the process was stopped while creating it) \
         — delete the file and start again"
    )]
    LogHeaderMissing,

    /// The table's contents break an invariant (see [`ContactTable::validate`]).
    ///
    /// [`ContactTable::validate`]: crate::ContactTable::validate
    #[error("invalid contact table: {0}")]
    Invalid(String),

    /// The elastic approach does not increase strictly with the load at some angle, so the
    /// force cannot be interpolated as a function of the approach (raw force model).
    #[error(
        "elastic approach is not strictly increasing with load at angle {angle_rad} rad \
         (angle index {angle_index}): {delta_before} m at {load_before} N but {delta_after} m \
         at {load_after} N; use the fitted force model or regenerate the table with a finer mesh \
         or a tighter solver tolerance"
    )]
    NonMonotone {
        /// The angle (rad).
        angle_rad: f64,
        /// Its index in `angles_rad`.
        angle_index: usize,
        /// The lower load (N).
        load_before: f64,
        /// The approach at the lower load (m).
        delta_before: f64,
        /// The next load (N).
        load_after: f64,
        /// The approach at the next load (m), not greater than `delta_before`.
        delta_after: f64,
    },

    /// Writing a CSV file failed.
    #[error("cannot write CSV file {}: {error}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The csv crate's error.
        error: csv::Error,
    },

    /// Writing a .npy file failed.
    #[error("cannot write .npy file {}: {error}", path.display())]
    Npy {
        /// The file.
        path: PathBuf,
        /// The error from npyz or the OS.
        error: std::io::Error,
    },

    /// Writing a JSON file failed.
    #[error("cannot write JSON file {}: {error}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// serde_json's error.
        error: serde_json::Error,
    },
}

impl TableError {
    /// An [`TableError::Io`] error for `path`.
    pub(crate) fn io(action: &'static str, path: &Path, error: std::io::Error) -> Self {
        TableError::Io {
            action,
            path: path.to_path_buf(),
            error,
        }
    }

    /// Attach a file name to an error about a file's contents.
    pub(crate) fn in_file(self, path: &Path) -> Self {
        match self {
            // These already name their file.
            e @ (TableError::Io { .. }
            | TableError::InFile { .. }
            | TableError::TooLarge { .. }
            | TableError::Csv { .. }
            | TableError::Npy { .. }
            | TableError::Json { .. }) => e,
            e => TableError::InFile {
                path: path.to_path_buf(),
                error: Box::new(e),
            },
        }
    }

    /// The error itself, or the error inside an [`TableError::InFile`] wrapper.
    pub fn without_path(&self) -> &TableError {
        match self {
            TableError::InFile { error, .. } => error.without_path(),
            e => e,
        }
    }
}

/// A short byte string shown with printable ASCII as text and other bytes as `\xNN`
/// (for magic-byte messages).
#[derive(Clone, PartialEq, Eq)]
pub struct ByteString(pub Vec<u8>);

impl fmt::Debug for ByteString {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("b\"")?;
        for &b in &self.0 {
            for c in std::ascii::escape_default(b) {
                fmt::Write::write_char(f, c as char)?;
            }
        }
        f.write_str("\"")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_string_shows_text_and_escapes() {
        let s = ByteString(b"RMCKPT\0\x01".to_vec());
        assert_eq!(format!("{s:?}"), r#"b"RMCKPT\x00\x01""#);
    }

    #[test]
    fn in_file_wraps_once_and_without_path_unwraps() {
        let path = Path::new("t.rmct");
        let e = TableError::ZeroVersion.in_file(path).in_file(path);
        assert!(matches!(e.without_path(), TableError::ZeroVersion));
        let msg = e.to_string();
        assert!(msg.starts_with("t.rmct: table format version 0"), "{msg}");
        assert_eq!(msg.matches("t.rmct").count(), 1, "{msg}");
    }
}
