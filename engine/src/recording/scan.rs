//! A validating walk over an MCAP file's records, from its start.
//!
//! Every chunk is decompressed and checked against its CRC before any of its
//! messages is handed on, and the data section's and the summary section's
//! CRCs are checked at their ends (MCAP spec: DataEnd.data_section_crc covers
//! every byte before the DataEnd record; Footer.summary_crc every byte from the
//! summary's start through the footer's summary_offset_start field). So a
//! flipped byte anywhere is found.
//!
//! Damage is told apart from a missing end: a file that breaks off inside or
//! after its last record (what SIGKILL leaves) is [`Ending::Truncated`]; a
//! record that cannot be right where more of the file follows is
//! [`Ending::Corrupt`], with the byte offset of the record.

use mcap::records::{Record, op};
use std::borrow::Cow;
use std::collections::HashMap;

/// How the walk over a file ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Ending {
    /// Read to its footer and closing magic; every CRC matched.
    Complete,
    /// The file breaks off at byte `at` (a killed or running run).
    Truncated { at: u64 },
    /// The record at byte `at` is damaged (`why`).
    Corrupt { at: u64, why: String },
}

/// A damaged stretch that a salvaging walk skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct Damage {
    pub at: u64,
    pub why: String,
    /// Where reading resumed (the next intact chunk), or the file's length.
    pub resumed_at: u64,
}

/// What a walk found.
#[derive(Clone, Debug)]
pub struct Walk {
    pub ending: Ending,
    /// With salvage: every damaged stretch skipped (the ending is then not
    /// `Corrupt`).
    pub damage: Vec<Damage>,
}

/// Why a record cannot be used; `framed` says whether its own length is
/// trustworthy (the next record starts right after it).
struct Bad {
    why: String,
    framed: bool,
}

const RECORD_HEAD: usize = 9; // opcode u8 + length u64

fn u64_at(data: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(data[at..at + 8].try_into().expect("8 bytes"))
}

/// A chunk's records, decompressed and checked against its size and CRC.
/// The output is sized for the header's size up to 32× the compressed bytes
/// (a damaged size field asks for no more) and grows with what the data
/// really holds: one allocation for a snapshot's chunk of ~10⁸ bytes, not a
/// doubling series of copies.
fn chunk_records(
    header: &mcap::records::ChunkHeader,
    compressed: &[u8],
) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let want = header.uncompressed_size;
    let bound = (compressed.len() as u64)
        .saturating_mul(32)
        .saturating_add(64);
    let mut out = Vec::with_capacity(usize::try_from(want.min(bound)).unwrap_or(0));
    match header.compression.as_str() {
        "" => out.extend_from_slice(compressed),
        "zstd" => {
            zstd::stream::read::Decoder::new(compressed)
                .map_err(|e| format!("zstd: {e}"))?
                .take(want.saturating_add(1))
                .read_to_end(&mut out)
                .map_err(|e| format!("zstd: {e}"))?;
        }
        other => return Err(format!("unknown compression '{other}'")),
    }
    if out.len() as u64 != want {
        return Err(format!(
            "holds {} bytes uncompressed where its header says {want}",
            out.len()
        ));
    }
    let crc = crc32fast::hash(&out);
    if header.uncompressed_crc != 0 && crc != header.uncompressed_crc {
        return Err(format!(
            "CRC {crc:08x} where its header says {:08x}",
            header.uncompressed_crc
        ));
    }
    Ok(out)
}

/// A message of a chunk: its channel id and its bytes (borrowed from the
/// chunk's decompressed records).
type ChunkMessage<'r> = (u16, Cow<'r, [u8]>);

/// The messages of one chunk's decompressed `records` (topic by channel
/// id), borrowed from them, all parsed before they are returned.
fn chunk_messages<'r>(
    records: &'r [u8],
    channels: &mut HashMap<u16, String>,
) -> Result<Vec<ChunkMessage<'r>>, String> {
    let mut out = Vec::new();
    for record in mcap::read::LinearReader::sans_magic(records) {
        match record.map_err(|e| e.to_string())? {
            Record::Channel(c) => {
                channels.insert(c.id, c.topic);
            }
            Record::Message { header, data } => out.push((header.channel_id, data)),
            _ => {}
        }
    }
    Ok(out)
}

/// A chunk's messages, decompressed and checked ([`chunk_records`], [`chunk_messages`]).
fn with_chunk_messages<T>(
    header: &mcap::records::ChunkHeader,
    compressed: &[u8],
    channels: &mut HashMap<u16, String>,
    f: impl FnOnce(&HashMap<u16, String>, Vec<ChunkMessage<'_>>) -> T,
) -> Result<T, String> {
    let records = chunk_records(header, compressed)?;
    let messages = chunk_messages(&records, channels)?;
    Ok(f(channels, messages))
}

/// Calls `f(topic, data)` for every message of `data` in file order until it
/// returns false. A damaged record stops the walk (`Ending::Corrupt`), or
/// with `salvage` is skipped to the next intact chunk and noted in `damage`.
pub fn walk<E>(
    data: &[u8],
    salvage: bool,
    mut f: impl FnMut(&str, &[u8]) -> Result<bool, E>,
) -> Result<Walk, E> {
    let mut damage = Vec::new();
    let len = data.len();
    if len < mcap::MAGIC.len() || data[..mcap::MAGIC.len()] != *mcap::MAGIC {
        let why = if mcap::MAGIC.starts_with(data) {
            "the file ends inside the MCAP magic".to_string()
        } else {
            "no MCAP magic at the start".to_string()
        };
        return Ok(Walk {
            ending: Ending::Corrupt { at: 0, why },
            damage,
        });
    }
    // A file that was closed ends with the magic: a record running past its
    // end is then damage, not a cut.
    let closed = len >= 2 * mcap::MAGIC.len() && data.ends_with(mcap::MAGIC);
    let mut channels: HashMap<u16, String> = HashMap::new();
    let mut pos = mcap::MAGIC.len();
    let mut deliver =
        |channels: &HashMap<u16, String>, id: u16, bytes: &[u8]| match channels.get(&id) {
            Some(topic) => f(topic, bytes),
            None => Ok(true),
        };
    loop {
        if len - pos < RECORD_HEAD {
            return Ok(Walk {
                ending: Ending::Truncated { at: pos as u64 },
                damage,
            });
        }
        let opcode = data[pos];
        let rlen = u64_at(data, pos + 1);
        let end = (pos + RECORD_HEAD)
            .checked_add(usize::try_from(rlen).unwrap_or(usize::MAX))
            .filter(|&e| e <= len);
        let outcome: Result<(usize, bool), Bad> = match end {
            _ if !(op::HEADER..=op::DATA_END).contains(&opcode) => Err(Bad {
                why: format!("unknown record opcode 0x{opcode:02x}"),
                framed: false,
            }),
            None if !closed => {
                return Ok(Walk {
                    ending: Ending::Truncated { at: pos as u64 },
                    damage,
                });
            }
            None => Err(Bad {
                why: format!("a record length of {rlen} bytes runs past the end of the file"),
                framed: false,
            }),
            Some(end) => {
                let body = &data[pos + RECORD_HEAD..end];
                match mcap::parse_record(opcode, body) {
                    Err(e) => Err(Bad {
                        why: format!("unreadable record: {e}"),
                        framed: true,
                    }),
                    Ok(Record::Chunk { header, data: c }) => {
                        let delivered = with_chunk_messages(
                            &header,
                            &c,
                            &mut channels,
                            |channels, messages| {
                                for (id, bytes) in &messages {
                                    if !deliver(channels, *id, bytes)? {
                                        return Ok(false);
                                    }
                                }
                                Ok(true)
                            },
                        );
                        match delivered {
                            Ok(go_on) => Ok((end, go_on?)),
                            Err(why) => Err(Bad {
                                why: format!("chunk: {why}"),
                                framed: true,
                            }),
                        }
                    }
                    Ok(Record::Channel(c)) => {
                        channels.insert(c.id, c.topic);
                        Ok((end, true))
                    }
                    Ok(Record::Message { header, data: m }) => {
                        let go_on = deliver(&channels, header.channel_id, &m)?;
                        Ok((end, go_on))
                    }
                    Ok(Record::DataEnd(d)) => {
                        let crc_bad = d.data_section_crc != 0
                            && crc32fast::hash(&data[..pos]) != d.data_section_crc;
                        if crc_bad && !salvage {
                            return Ok(Walk {
                                ending: Ending::Corrupt {
                                    at: pos as u64,
                                    why: format!(
                                        "the data section's CRC does not match: a byte before {pos} \
                                         that no chunk CRC covers is damaged"
                                    ),
                                },
                                damage,
                            });
                        }
                        // Damage already skipped explains the mismatch.
                        if crc_bad && damage.is_empty() {
                            damage.push(Damage {
                                at: pos as u64,
                                why: "the data section's CRC does not match: damage outside \
                                      every chunk (the frames read are intact)"
                                    .into(),
                                resumed_at: end as u64,
                            });
                        }
                        let ending = match summary_check(data, end) {
                            Ok(()) => Ending::Complete,
                            // Cut inside the summary: every message was read.
                            Err(_) if !closed => Ending::Truncated { at: len as u64 },
                            Err((at, why)) if !salvage => Ending::Corrupt { at, why },
                            Err((at, why)) => {
                                damage.push(Damage {
                                    at,
                                    why,
                                    resumed_at: len as u64,
                                });
                                Ending::Complete
                            }
                        };
                        return Ok(Walk { ending, damage });
                    }
                    Ok(Record::Footer(_)) => Err(Bad {
                        why: "a footer before the data section's end".into(),
                        framed: true,
                    }),
                    Ok(_) => Ok((end, true)),
                }
            }
        };
        match outcome {
            Ok((_, false)) => {
                return Ok(Walk {
                    ending: Ending::Complete,
                    damage,
                });
            }
            Ok((next, true)) => pos = next,
            Err(bad) if !salvage => {
                return Ok(Walk {
                    ending: Ending::Corrupt {
                        at: pos as u64,
                        why: bad.why,
                    },
                    damage,
                });
            }
            Err(bad) => {
                let from = match (bad.framed, end) {
                    (true, Some(end)) => end,
                    _ => pos + 1,
                };
                let next = next_intact_chunk(data, from, &mut channels.clone()).unwrap_or(len);
                damage.push(Damage {
                    at: pos as u64,
                    why: bad.why,
                    resumed_at: next as u64,
                });
                if next >= len {
                    return Ok(Walk {
                        ending: Ending::Truncated { at: len as u64 },
                        damage,
                    });
                }
                pos = next;
            }
        }
    }
}

/// The offset of the first chunk record at or after `from` that reads whole
/// and matches its CRC (where a salvaging walk picks up again).
fn next_intact_chunk(
    data: &[u8],
    from: usize,
    channels: &mut HashMap<u16, String>,
) -> Option<usize> {
    let len = data.len();
    (from..len.saturating_sub(RECORD_HEAD)).find(|&p| {
        if data[p] != op::CHUNK {
            return false;
        }
        let Some(end) = usize::try_from(u64_at(data, p + 1))
            .ok()
            .and_then(|l| (p + RECORD_HEAD).checked_add(l))
            .filter(|&e| e <= len)
        else {
            return false;
        };
        match mcap::parse_record(op::CHUNK, &data[p + RECORD_HEAD..end]) {
            Ok(Record::Chunk { header, data: c }) => {
                with_chunk_messages(&header, &c, channels, |_, _| ()).is_ok()
            }
            _ => false,
        }
    })
}

/// Checks what follows the data section: the summary records, the footer
/// and the closing magic, with the summary's CRC.
fn summary_check(data: &[u8], data_end: usize) -> Result<(), (u64, String)> {
    let len = data.len();
    let magic = mcap::MAGIC.len();
    // Footer: opcode, length 20, summary_start u64, summary_offset_start u64, crc u32.
    let footer_len = RECORD_HEAD + 20;
    if len < data_end + footer_len + magic || !data.ends_with(mcap::MAGIC) {
        return Err((
            data_end as u64,
            "the file does not end with a footer and the MCAP magic".into(),
        ));
    }
    let footer = len - magic - footer_len;
    if data[footer] != op::FOOTER || u64_at(data, footer + 1) != 20 {
        return Err((
            footer as u64,
            "no footer record before the closing magic".into(),
        ));
    }
    let summary_start = u64_at(data, footer + RECORD_HEAD);
    let crc = u32::from_le_bytes(
        data[footer + RECORD_HEAD + 16..footer + RECORD_HEAD + 20]
            .try_into()
            .expect("4 bytes"),
    );
    let start = if summary_start == 0 {
        footer
    } else {
        usize::try_from(summary_start).unwrap_or(usize::MAX)
    };
    if start != data_end && summary_start != 0 {
        return Err((
            footer as u64,
            format!("the footer puts the summary at byte {summary_start}, not at {data_end}"),
        ));
    }
    if summary_start == 0 && footer != data_end {
        return Err((
            data_end as u64,
            "bytes between the data section and a footer without summary".into(),
        ));
    }
    if crc != 0 && crc32fast::hash(&data[start..footer + RECORD_HEAD + 16]) != crc {
        return Err((
            start as u64,
            "the summary section's CRC does not match".into(),
        ));
    }
    Ok(())
}
