//! Mutation fuzzing of the decoders of untrusted input: contact tables, sweep checkpoints,
//! shard part files and simulation scenarios. Shared by the short proptest of the default
//! suite (`tests/tests/fuzz.rs`) and the long run of `scripts/fuzz.sh` (≥ 1e6 cases).
//!
//! Every case starts from a valid input (a seed) and mutates it in one of four ways:
//!
//! * **raw**: flip, overwrite, insert or delete bytes anywhere (the checksums then mostly
//!   catch it);
//! * **hostile payload**: the same inside the payload, after which the lengths and CRCs are
//!   rewritten, so that the decoder must judge the content itself ("valid CRC, hostile
//!   payload");
//! * **hostile values**: overwrite aligned 8-byte slots of the payload with NaN, ±inf, 0,
//!   -4.2e274, 1e300, huge integers and the like, lengths and CRCs rewritten;
//! * **scenario text**: replace numbers of the benchmark TOML with hostile ones, drop,
//!   duplicate or garble lines.
//!
//! A case passes when the decoder returns (Ok or Err) without panicking; [`Outcome`] counts
//! which.

use std::path::Path;

use contact_precompute::sweep::{decode_checkpoint, CaseRecord, CheckpointHeader};
use tables::codec::{RecordLog, HEADER_LEN};
use tables::WheelSurface;

/// xorshift64*: a small deterministic generator, so that a failing case can be replayed
/// from its seed.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed` (any value).
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15 | 1)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// A number in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// A value that breaks assumptions.
    pub fn hostile_f64(&mut self) -> f64 {
        const V: [f64; 16] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            -1.0,
            1e300,
            -1e300,
            -4.2e274,
            1e9,
            1e-300,
            f64::MIN_POSITIVE,
            f64::MAX,
            5e-324,
            0.5,
            3.2,
        ];
        match self.below(3) {
            0 => V[self.below(V.len())],
            1 => f64::from_bits(self.next_u64()),
            _ => (self.below(2000) as f64 - 1000.0) * 10f64.powi(self.below(40) as i32 - 20),
        }
    }
}

/// What is fuzzed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// `tables::decode` (the table file).
    Table,
    /// `decode_checkpoint` of a sweep checkpoint.
    Checkpoint,
    /// `decode_checkpoint` of a shard part file.
    Part,
    /// `Scenario::from_toml`, `validate` and the table checks.
    Scenario,
}

/// All targets.
pub const TARGETS: [Target; 4] = [
    Target::Table,
    Target::Checkpoint,
    Target::Part,
    Target::Scenario,
];

/// The valid inputs the mutations start from.
pub struct Seeds {
    table: Vec<u8>,
    table_value: tables::ContactTable,
    checkpoint: Vec<u8>,
    part: Vec<u8>,
    scenario: String,
}

impl Seeds {
    /// Build the seeds: a synthetic table, a checkpoint and a part of a small plan (the
    /// records are synthetic too, so no contact problem is solved), the benchmark scenario.
    pub fn new() -> Self {
        let loads = [1e4, 5e4, 1e5, 2.5e5];
        let surface = WheelSurface::FreshFlat { length_m: 0.0927 };
        let table_value = tables::test_support::hertz_table(
            surface.clone(),
            crate::angles_deg(-10.0, 10.0, 8),
            &loads,
            9.6e10,
        );
        let table = tables::encode(&table_value);
        let plan = crate::plan(surface, "-10:2.5:10", &loads);
        let records: Vec<CaseRecord> = table_value
            .cases
            .iter()
            .enumerate()
            .map(|(index, &result)| CaseRecord {
                index: index as u64,
                result,
            })
            .collect();
        let header = CheckpointHeader {
            software_version: contact_precompute::sweep::SOFTWARE_VERSION.to_string(),
            plan: plan.clone(),
            shard: None,
        };
        let checkpoint = RecordLog::encode(&header, &records[..13]).unwrap();
        let shard = contact_precompute::shard::ShardSpec::new(2, 3).unwrap();
        let part_header = CheckpointHeader {
            shard: Some(shard),
            ..header
        };
        let owned: Vec<CaseRecord> = records
            .iter()
            .filter(|r| shard.owns_angle(r.index as usize / loads.len()))
            .cloned()
            .collect();
        let part = RecordLog::encode(&part_header, &owned).unwrap();
        Seeds {
            table,
            table_value,
            checkpoint,
            part,
            scenario: sim_core::run::scenario::BENCHMARK_TOML.to_string(),
        }
    }
}

impl Default for Seeds {
    fn default() -> Self {
        Self::new()
    }
}

/// How one case ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Outcome {
    /// Decoded (and checked) without error.
    pub accepted: u64,
    /// Refused with an error.
    pub refused: u64,
}

impl Outcome {
    /// Add another count.
    pub fn add(&mut self, o: Outcome) {
        self.accepted += o.accepted;
        self.refused += o.refused;
    }
}

/// Run one case of `target` from `seed`: mutate the target's seed input and decode it.
/// Panics only if the decoder panics.
pub fn run_case(seeds: &Seeds, target: Target, seed: u64) -> Outcome {
    let mut rng = Rng::new(seed);
    let ok = match target {
        Target::Table => {
            let bytes = mutate_table(&seeds.table, &mut rng);
            tables::decode(&bytes).is_ok()
        }
        Target::Checkpoint | Target::Part => {
            let seed_bytes = if target == Target::Part {
                &seeds.part
            } else {
                &seeds.checkpoint
            };
            let bytes = mutate_log(seed_bytes, &mut rng);
            decode_checkpoint(&bytes, Path::new("fuzz.partial")).is_ok()
        }
        Target::Scenario => {
            let text = mutate_scenario(&seeds.scenario, &mut rng);
            scenario_case(&text, &seeds.table_value)
        }
    };
    if ok {
        Outcome {
            accepted: 1,
            refused: 0,
        }
    } else {
        Outcome {
            accepted: 0,
            refused: 1,
        }
    }
}

/// Parse, validate and check against a table: what `railmodal simulate` does before it
/// builds a model.
fn scenario_case(text: &str, table: &tables::ContactTable) -> bool {
    let Ok(s) = sim_core::run::scenario::Scenario::from_toml(text, Path::new("fuzz.toml")) else {
        return false;
    };
    if s.validate().is_err() {
        return false;
    }
    let _ = s
        .contact
        .resolved_hertz_constant(s.irregularity.wheel_radius_m);
    // The benchmark's rounded flat does not fit the fresh-flat table: the check must say so
    // (or accept a mutated scenario that fits) without panicking.
    let _ =
        sim_core::run::table_check::check_table_against_scenario(table, Path::new("t.rmct"), &s);
    true
}

/// Byte-level edits of `bytes[from..]`: 1 to 8 flips, overwrites, insertions or deletions.
fn edit_bytes(bytes: &mut Vec<u8>, from: usize, rng: &mut Rng) {
    for _ in 0..1 + rng.below(8) {
        let span = bytes.len().saturating_sub(from);
        if span == 0 {
            bytes.push(rng.next_u64() as u8);
            continue;
        }
        let i = from + rng.below(span);
        match rng.below(5) {
            0 => bytes[i] ^= 1 << rng.below(8),
            1 => bytes[i] = rng.next_u64() as u8,
            2 => bytes.insert(i, rng.next_u64() as u8),
            3 => {
                bytes.remove(i);
            }
            _ => {
                // Overwrite an aligned 8-byte slot with a hostile value.
                let j = from + (i - from) / 8 * 8;
                if j + 8 <= bytes.len() {
                    let v = if rng.below(4) == 0 {
                        (rng.next_u64() >> rng.below(64)).to_le_bytes()
                    } else {
                        rng.hostile_f64().to_le_bytes()
                    };
                    bytes[j..j + 8].copy_from_slice(&v);
                }
            }
        }
    }
}

/// A mutated table file: raw edits (1 in 4), or payload edits with the length and CRC
/// rewritten.
fn mutate_table(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    if rng.below(4) == 0 {
        edit_bytes(&mut bytes, 0, rng);
        if rng.below(4) == 0 {
            let n = rng.below(bytes.len() + 1);
            bytes.truncate(n);
        }
        return bytes;
    }
    edit_bytes(&mut bytes, HEADER_LEN, rng);
    let payload = bytes.len() - HEADER_LEN;
    let crc = crc32fast::hash(&bytes[HEADER_LEN..]);
    bytes[12..20].copy_from_slice(&(payload as u64).to_le_bytes());
    bytes[20..24].copy_from_slice(&crc.to_le_bytes());
    bytes
}

/// The frames (offset of the length field, payload length) of a record log.
fn frames(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 8 <= bytes.len() {
        let len = u32::from_le_bytes(bytes[pos..pos + 4].try_into().unwrap()) as usize;
        if pos + 8 + len > bytes.len() {
            break;
        }
        out.push((pos, len));
        pos += 8 + len;
    }
    out
}

/// A mutated record log: raw edits (1 in 4), or edits of one record's payload (the header
/// record 1 time in 3) with that record's length and CRC rewritten.
fn mutate_log(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    if rng.below(4) == 0 {
        edit_bytes(&mut bytes, 0, rng);
        if rng.below(4) == 0 {
            let n = rng.below(bytes.len() + 1);
            bytes.truncate(n);
        }
        return bytes;
    }
    let frames = frames(&bytes);
    let k = if rng.below(3) == 0 {
        0
    } else {
        rng.below(frames.len())
    };
    let (pos, len) = frames[k];
    let mut payload = bytes[pos + 8..pos + 8 + len].to_vec();
    edit_bytes(&mut payload, 0, rng);
    let len_bytes = (payload.len() as u32).to_le_bytes();
    let mut hasher = crc32fast::Hasher::new();
    hasher.update(&len_bytes);
    hasher.update(&payload);
    let mut framed = len_bytes.to_vec();
    framed.extend_from_slice(&hasher.finalize().to_le_bytes());
    framed.extend_from_slice(&payload);
    bytes.splice(pos..pos + 8 + len, framed);
    bytes
}

/// A mutated scenario: numbers replaced by hostile ones, lines dropped, duplicated or
/// garbled.
fn mutate_scenario(seed: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = seed.lines().map(str::to_string).collect();
    for _ in 0..1 + rng.below(6) {
        let i = rng.below(lines.len());
        match rng.below(6) {
            0..=2 => {
                // Replace the value of a `key = value` line.
                if let Some((key, _)) = lines[i].split_once('=') {
                    let v = rng.hostile_f64();
                    let value = match rng.below(6) {
                        0 => format!("{}", rng.next_u64() >> rng.below(64)),
                        1 => format!("-{}", rng.below(1000)),
                        2 => "\"garbage\"".to_string(),
                        3 => "[1, 2, 1e308]".to_string(),
                        _ if v.is_nan() => "nan".to_string(),
                        _ if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.to_string(),
                        _ => format!("{v:e}"),
                    };
                    lines[i] = format!("{key}= {value}");
                }
            }
            3 => {
                lines.remove(i);
            }
            4 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            _ => {
                let mut b = lines[i].clone().into_bytes();
                if !b.is_empty() {
                    let j = rng.below(b.len());
                    b[j] = b"=[]{}\"#.,-e0x"[rng.below(13)];
                }
                lines[i] = String::from_utf8_lossy(&b).into_owned();
            }
        }
        if lines.is_empty() {
            break;
        }
    }
    lines.join("\n")
}
