//! `history.csv` written on a thread of its own: the run queues each sampled row, and the
//! writer formats the numbers ([`csv_number`]) and writes them while the run goes on.
//!
//! # Why
//! A run samples 20 000 rows a simulated second, 11 numbers each for the wheelset, and each
//! number costs about 80 ns to format (the shortest digits that read back, Ryū's): about
//! 18 ms a simulated second, on the integration's own core a tenth of the benchmark's
//! integration at its defaults and more at looser tolerances. Queued in batches of
//! [`BATCH_ROWS`] rows to a writer thread, the run spends a copy of the values instead.
//!
//! # Nothing lost
//! [`HistoryCsv::finish`] (or dropping the writer, on an error path) sends what is queued,
//! waits for the writer and returns its first error: an interrupted or failed run's file
//! has every row sampled up to the stop, in order, the same bytes as written inline. At
//! most [`QUEUED_BATCHES`] batches wait for the writer, so the memory is bounded whatever
//! the disk's speed. A write error stops the writer; the run sees it at its next batch.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;

use crate::io::csv_number;
use crate::SimError;

/// Rows a batch holds before it goes to the writer (12.8 ms simulated at 20 kHz).
pub const BATCH_ROWS: usize = 256;

/// Batches that may wait for the writer before the run waits for it.
pub const QUEUED_BATCHES: usize = 4;

/// `history.csv` being written: its header at once, its rows by the writer thread.
pub struct HistoryCsv {
    path: PathBuf,
    /// Values per row (the header's columns).
    width: usize,
    /// Rows not yet sent, one after the other.
    batch: Vec<f64>,
    sender: Option<SyncSender<Vec<f64>>>,
    writer: Option<JoinHandle<Result<(), SimError>>>,
}

impl HistoryCsv {
    /// Create `path` with the header `columns` and start its writer.
    pub fn create(path: &Path, columns: &[String]) -> Result<Self, SimError> {
        let io = |e| SimError::io("writing", path, e);
        let mut file = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        writeln!(file, "{}", columns.join(",")).map_err(io)?;
        let width = columns.len().max(1);
        let (sender, batches) = sync_channel::<Vec<f64>>(QUEUED_BATCHES);
        let owned = path.to_path_buf();
        let writer = std::thread::Builder::new()
            .name("history.csv".into())
            .spawn(move || {
                let io = |e| SimError::io("writing", &owned, e);
                let mut line = Vec::new();
                for batch in batches {
                    line.clear();
                    for row in batch.chunks(width) {
                        push_row(&mut line, row);
                    }
                    file.write_all(&line).map_err(io)?;
                }
                file.flush().map_err(io)
            })
            .map_err(|e| SimError::io("starting the writer of", path, e))?;
        Ok(HistoryCsv {
            path: path.to_path_buf(),
            width,
            batch: Vec::with_capacity(BATCH_ROWS * width),
            sender: Some(sender),
            writer: Some(writer),
        })
    }

    /// Queue one row (as many values as the header has columns); the writer's error, if it
    /// has stopped on one.
    pub fn write(&mut self, row: &[f64]) -> Result<(), SimError> {
        debug_assert_eq!(row.len(), self.width, "a row of history.csv");
        self.batch.extend_from_slice(row);
        if self.batch.len() >= BATCH_ROWS * self.width {
            self.send()?;
        }
        Ok(())
    }

    /// Write every queued row, close the file and return the writer's first error.
    pub fn finish(&mut self) -> Result<(), SimError> {
        let sent = if self.batch.is_empty() {
            Ok(())
        } else {
            self.send()
        };
        let joined = self.join();
        sent.and(joined)
    }

    fn send(&mut self) -> Result<(), SimError> {
        let full = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH_ROWS * self.width));
        let stopped = match &self.sender {
            Some(sender) => sender.send(full).is_err(),
            None => true,
        };
        if stopped {
            // The writer has returned: its error (a stopped writer always has one).
            return Err(self.join().err().unwrap_or_else(|| self.stopped()));
        }
        Ok(())
    }

    /// Close the queue and wait for the writer.
    fn join(&mut self) -> Result<(), SimError> {
        self.sender = None;
        match self.writer.take() {
            Some(writer) => writer.join().unwrap_or_else(|_| Err(self.stopped())),
            None => Ok(()),
        }
    }

    fn stopped(&self) -> SimError {
        SimError::io(
            "writing",
            &self.path,
            std::io::Error::other("the history.csv writer stopped"),
        )
    }
}

impl Drop for HistoryCsv {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// One row, the values as `{:e}` writes them ([`csv_number`]), comma-separated.
fn push_row(line: &mut Vec<u8>, row: &[f64]) {
    for (i, &v) in row.iter().enumerate() {
        if i > 0 {
            line.push(b',');
        }
        csv_number::push_lower_exp(line, v);
    }
    line.push(b'\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The file holds the header and every row in order, the bytes of the rows formatted
    /// inline, for a row count that is not a whole number of batches; dropping the writer
    /// without `finish` writes everything too.
    #[test]
    fn writes_every_row_in_order_as_formatted_inline() {
        let dir =
            std::env::temp_dir().join(format!("railmodal-history-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let columns: Vec<String> = ["t_s", "a", "b"].iter().map(|c| c.to_string()).collect();
        let rows: Vec<[f64; 3]> = (0..(3 * BATCH_ROWS + 17))
            .map(|i| {
                let t = i as f64 * 5e-5;
                [t, (1e3 * t).sin() * 7.5e4, -1.0 / (1.0 + i as f64)]
            })
            .collect();
        let mut expected = b"t_s,a,b\n".to_vec();
        for r in &rows {
            push_row(&mut expected, r);
        }
        for finish in [true, false] {
            let path = dir.join(format!("history-{finish}.csv"));
            let mut csv = HistoryCsv::create(&path, &columns).unwrap();
            for r in &rows {
                csv.write(r).unwrap();
            }
            if finish {
                csv.finish().unwrap();
            } else {
                drop(csv);
            }
            assert_eq!(std::fs::read(&path).unwrap(), expected, "finish: {finish}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A file that cannot be written reports the error, naming it, instead of losing rows
    /// silently (`/dev/full` accepts the open and fails every write).
    #[cfg(target_os = "linux")]
    #[test]
    fn a_failed_write_is_reported() {
        let path = Path::new("/dev/full");
        if !path.exists() {
            return;
        }
        let columns = vec!["t_s".to_string()];
        let result = HistoryCsv::create(path, &columns).and_then(|mut csv| {
            for i in 0..(2 * BATCH_ROWS * QUEUED_BATCHES) {
                csv.write(&[i as f64])?;
            }
            csv.finish()
        });
        let e = result.expect_err("/dev/full is full").to_string();
        assert!(e.contains("/dev/full"), "{e}");
    }
}
