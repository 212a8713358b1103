//! The checkpoint file's framing, below the learner: the magic line, then three length-prefixed
//! (u64, little-endian) blocks: a JSON header, the model (burnpack bytes), the optimiser state
//! (burnpack bytes; empty in a file holding a policy alone), each followed by the SHA-256 of its
//! bytes (checkpoint v2: a file that travelled between machines and lost or flipped a bit is
//! refused with the block's name, not played). What the blocks mean is the learner's
//! ([`crate::rl::checkpoint`]); here they are bytes, so that a curriculum can check a checkpoint
//! file it names without the learner. Files of v1 (no digests) still read.

use std::path::Path;

use sha2::{Digest, Sha256};

/// First bytes of every checkpoint file written.
pub const MAGIC: &[u8] = b"soccer_engine checkpoint v2\n";

/// First bytes of a checkpoint file written before the blocks carried their digests.
pub const MAGIC_V1: &[u8] = b"soccer_engine checkpoint v1\n";

/// The largest checkpoint read (a 3 × 512 policy with its Adam state is a few MB).
pub const MAX_CHECKPOINT_BYTES: u64 = 1 << 30;

/// Bytes of a block's digest.
const DIGEST: usize = 32;

/// The blocks' names, in the file's order.
const BLOCK_NAMES: [&str; 3] = ["header", "model", "optimiser"];

/// The three blocks of a checkpoint file.
#[derive(Clone, Debug, PartialEq)]
pub struct Blocks {
    /// The header, JSON.
    pub header: Vec<u8>,
    /// The networks.
    pub model: Vec<u8>,
    /// The optimiser state (empty in a policy file).
    pub optim: Vec<u8>,
    /// Whether the blocks carried digests (and matched them): false for a v1 file.
    pub checksummed: bool,
}

/// The bytes of a checkpoint file holding `header`, `model` and `optim`, each block followed by
/// its SHA-256.
pub fn frame(header: &[u8], model: &[u8], optim: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(
        MAGIC.len() + header.len() + model.len() + optim.len() + 3 * (8 + DIGEST),
    );
    out.extend_from_slice(MAGIC);
    for block in [header, model, optim] {
        out.extend_from_slice(&(block.len() as u64).to_le_bytes());
        out.extend_from_slice(block);
        out.extend_from_slice(&Sha256::digest(block));
    }
    out
}

/// Reads the blocks of the checkpoint or policy file at `path` (at most
/// [`MAX_CHECKPOINT_BYTES`]), checking each block against its digest; every error names the
/// file, and a block that fails its digest is named.
pub fn read(path: &Path) -> Result<Blocks, String> {
    let at = |what: String| format!("{}: {what}", path.display());
    let bytes = crate::run_folder::read_bounded(path, MAX_CHECKPOINT_BYTES)
        .map_err(|e| at(format!("cannot be read: it {e}")))?;
    let (rest, checksummed) = if let Some(rest) = bytes.strip_prefix(MAGIC) {
        (rest, true)
    } else if let Some(rest) = bytes.strip_prefix(MAGIC_V1) {
        (rest, false)
    } else {
        return Err(at(
            "not a soccer_engine checkpoint (its first line is wrong)".into(),
        ));
    };
    let mut blocks = Vec::with_capacity(3);
    let mut rest = rest;
    for name in BLOCK_NAMES {
        let truncated = || at(format!("truncated in its {name} block"));
        let (len, tail) = rest.split_at_checked(8).ok_or_else(truncated)?;
        let len = u64::from_le_bytes(len.try_into().expect("8 bytes")) as usize;
        let (block, mut tail) = tail.split_at_checked(len).ok_or_else(truncated)?;
        if checksummed {
            let (digest, after) = tail.split_at_checked(DIGEST).ok_or_else(truncated)?;
            if Sha256::digest(block).as_slice() != digest {
                return Err(at(format!(
                    "its {name} block does not match its SHA-256: the file is damaged (a \
                     changed or lost byte); copy it again or go back to an earlier checkpoint"
                )));
            }
            tail = after;
        }
        blocks.push(block.to_vec());
        rest = tail;
    }
    if !rest.is_empty() {
        return Err(at(format!(
            "{} unexpected bytes after the last block",
            rest.len()
        )));
    }
    let optim = blocks.pop().expect("three");
    let model = blocks.pop().expect("three");
    let header = blocks.pop().expect("three");
    Ok(Blocks {
        header,
        model,
        optim,
        checksummed,
    })
}

/// The message of a header block that is not the header it should be.
pub fn malformed_header(path: &Path, e: &serde_json::Error) -> String {
    format!("{}: malformed header: {e}", path.display())
}

/// The header's required top-level fields (the learner's `Header` without its optional ones),
/// each left unread: enough for a curriculum to refuse a header that is not one when it loads.
#[derive(serde::Deserialize)]
#[expect(dead_code, reason = "the fields are checked for presence, never read")]
struct HeaderFields {
    config_hash: String,
    spec: serde::de::IgnoredAny,
    shape: serde::de::IgnoredAny,
    counters: serde::de::IgnoredAny,
    normalizer: serde::de::IgnoredAny,
    rng: serde::de::IgnoredAny,
    env_rngs: serde::de::IgnoredAny,
}

/// Checks that `path` is a checkpoint or policy file of a locomotion task ([`check`], and its
/// header records a locomotion layout).
pub fn check_locomotion(path: &Path) -> Result<(), String> {
    let blocks = checked(path)?;
    #[derive(serde::Deserialize)]
    struct Locomotion {
        locomotion_layout: Option<serde::de::IgnoredAny>,
    }
    match serde_json::from_slice::<Locomotion>(&blocks.header) {
        Ok(Locomotion {
            locomotion_layout: Some(_),
        }) => Ok(()),
        Ok(_) => Err(format!(
            "{}: not a locomotion policy (its checkpoint has no locomotion layout)",
            path.display()
        )),
        Err(e) => Err(malformed_header(path, &e)),
    }
}

/// Checks that `path` is a checkpoint or policy file: readable, framed as above, with a JSON
/// header that has every field a header must have (the messages are [`read`]'s and the
/// learner's). Whether each field's value fits the learner is the learner's to say when it loads
/// the file.
pub fn check(path: &Path) -> Result<(), String> {
    checked(path).map(|_| ())
}

/// [`check`], keeping the blocks read.
fn checked(path: &Path) -> Result<Blocks, String> {
    let blocks = read(path)?;
    serde_json::from_slice::<HeaderFields>(&blocks.header)
        .map_err(|e| malformed_header(path, &e))?;
    Ok(blocks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_framed_file_reads_back_its_blocks_and_a_damaged_one_says_where() {
        let dir = std::env::temp_dir().join(format!("soccer_ckpt_file_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.bin");
        let header = br#"{"config_hash":"h","spec":{},"shape":{},"counters":{},"normalizer":{},"rng":[],"env_rngs":[]}"#;
        let bytes = frame(header, b"model", b"");
        std::fs::write(&path, &bytes).unwrap();
        let blocks = read(&path).unwrap();
        assert_eq!(
            (&blocks.header[..], &blocks.model[..], &blocks.optim[..]),
            (&header[..], &b"model"[..], &b""[..])
        );
        assert!(check(&path).is_ok());
        assert!(blocks.checksummed);
        std::fs::write(
            &path,
            &bytes[..MAGIC.len() + 8 + header.len() + DIGEST + 8 + 2],
        )
        .unwrap();
        let e = read(&path).unwrap_err();
        assert!(e.ends_with("truncated in its model block"), "{e}");
        std::fs::write(&path, frame(b"not json", b"", b"")).unwrap();
        let e = check(&path).unwrap_err();
        assert!(e.contains("malformed header: "), "{e}");
        std::fs::write(&path, frame(br#"{"config_hash":"h"}"#, b"", b"")).unwrap();
        let e = check(&path).unwrap_err();
        assert!(e.contains("malformed header: missing field `spec`"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn one_flipped_bit_is_refused_naming_its_block_and_a_v1_file_still_reads() {
        let dir = std::env::temp_dir().join(format!("soccer_ckpt_flip_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.bin");
        let (header, model, optim) = (&b"{}"[..], &b"networks"[..], &b"adam"[..]);
        let bytes = frame(header, model, optim);
        // A bit in each block's bytes, then one in a digest.
        let model_at = MAGIC.len() + 8 + header.len() + DIGEST + 8;
        let optim_at = model_at + model.len() + DIGEST + 8;
        for (at, name) in [
            (MAGIC.len() + 8, "header"),
            (model_at + 3, "model"),
            (optim_at + 1, "optimiser"),
            (optim_at + optim.len() + 5, "optimiser"),
        ] {
            let mut damaged = bytes.clone();
            damaged[at] ^= 0x40;
            std::fs::write(&path, &damaged).unwrap();
            let e = read(&path).unwrap_err();
            assert!(
                e.contains(&format!("its {name} block does not match its SHA-256")),
                "{at}: {e}"
            );
        }
        // The same blocks framed as before digests: read, and said to be unchecked.
        let mut v1 = MAGIC_V1.to_vec();
        for block in [header, model, optim] {
            v1.extend_from_slice(&(block.len() as u64).to_le_bytes());
            v1.extend_from_slice(block);
        }
        std::fs::write(&path, &v1).unwrap();
        let blocks = read(&path).unwrap();
        assert_eq!((&blocks.model[..], blocks.checksummed), (model, false));
        std::fs::remove_dir_all(&dir).ok();
    }
}
