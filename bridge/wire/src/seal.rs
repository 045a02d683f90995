//! End-to-end run keys (protocol version 4): a run belongs to its two ends, whatever carries it.
//!
//! The master's `start` holds a fresh X25519 public key; the controller answers with its own
//! (in the `hello` of its first message) and both derive the run's key with HKDF-SHA256 over the
//! [`transcript`] (run, controller, both public keys). Every later message of the run is sealed
//! with ChaCha20-Poly1305 under that key, its counter `n` and direction in the nonce, and its
//! frame's header (flags, counter, run) with the direction as the associated data: nobody else
//! reads it, forges it, re-marks it, replays it or reflects it. A message too
//! long for one sample travels as consecutive fragments (`more`), reassembled only after each
//! fragment has been opened, so only the run's two ends can make the other side buffer.

use base64::engine::general_purpose::STANDARD as B64;
use base64::Engine;
use ring::aead::{Aad, LessSafeKey, Nonce, UnboundKey, CHACHA20_POLY1305};
use ring::hkdf;
use serde::{Deserialize, Serialize};
use x25519_dalek::{PublicKey, StaticSecret};

/// Plaintext bytes per fragment: sealed and in base64 with the envelope (and a hello with a
/// certificate), a fragment stays within [`crate::MAX_MESSAGE`].
pub const FRAGMENT: usize = 40_000;

/// Most plaintext bytes of one message, reassembled: the largest plan the scenario bounds
/// allow (10^5 windows of up to 100 actuators) is about 45 MB.
pub const MAX_SEALED: usize = 64 << 20;

/// HKDF's salt: names the protocol and its version, so no other use of X25519 derives this key.
const SALT: &[u8] = b"esaa/4 run key";

/// Which way a message goes: in its nonce and associated data, so nobody can reflect a
/// master's message back to it as the controller's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    ToController = 0,
    ToMaster = 1,
}

/// Why a sealed message was not taken.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SealError {
    #[error("not a public key (32 bytes in base64)")]
    Key,
    #[error("the key agreement gave no shared secret (a low-order public key)")]
    Agreement,
    #[error("does not open under the run's key (forged, corrupted or of another run)")]
    Open,
    #[error("message {got} after {seen}: a replay or reordering")]
    Replay { got: u64, seen: u64 },
    #[error("fragment {got} does not follow fragment {seen}")]
    Gap { got: u64, seen: u64 },
    #[error("a message of more than {MAX_SEALED} bytes")]
    TooLarge,
    #[error("a fragment, where only whole messages are taken")]
    Fragment,
}

/// A sealed frame's flags byte: more fragments follow.
pub const MORE: u8 = 1;
/// A sealed frame's flags byte: a hello follows the run id (only in a controller's first frame).
pub const HELLO: u8 = 2;

/// A sealed frame's flags byte.
pub fn flags(more: bool, hello: bool) -> u8 {
    (if more { MORE } else { 0 }) | (if hello { HELLO } else { 0 })
}

/// The header of a sealed frame, as it travels and as its seal authenticates it: the marker
/// [`crate::FRAME`], the flags, the counter n (8 bytes big-endian), the run id's length (1 byte)
/// and the run id; with room for `more` bytes after it.
pub(crate) fn header(run: &str, n: u64, flags: u8, more: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(11 + run.len() + more);
    out.push(crate::FRAME);
    out.push(flags);
    out.extend_from_slice(&n.to_be_bytes());
    // Run ids are checked ids, at most 64 bytes.
    out.push(u8::try_from(run.len()).expect("run ids are at most 64 bytes"));
    out.extend_from_slice(run.as_bytes());
    out
}

/// The bytes both ends bind a run key to, and a certificate holder signs: the protocol, the
/// run, the controller and both public keys, each field length-prefixed.
pub fn transcript(
    run: &str,
    controller: &str,
    master_key: &[u8],
    controller_key: &[u8],
) -> Vec<u8> {
    let mut out = b"esaa/4".to_vec();
    for part in [
        run.as_bytes(),
        controller.as_bytes(),
        master_key,
        controller_key,
    ] {
        // Ids are at most 64 bytes, keys 32: a byte of length is enough and unambiguous.
        out.push(u8::try_from(part.len()).expect("ids and keys are short"));
        out.extend_from_slice(part);
    }
    out
}

/// One end's key for one offer of a run. The secret can be used more than once, so that an
/// answer that fails to open (forged) does not use it up before the genuine one comes.
pub struct Ephemeral {
    secret: StaticSecret,
    public: PublicKey,
}

impl Default for Ephemeral {
    fn default() -> Self {
        Self::new()
    }
}

impl Ephemeral {
    pub fn new() -> Self {
        let mut bytes = [0u8; 32];
        ring::rand::SecureRandom::fill(&ring::rand::SystemRandom::new(), &mut bytes)
            .expect("the system's random source");
        let secret = StaticSecret::from(bytes);
        let public = PublicKey::from(&secret);
        Self { secret, public }
    }

    /// The public key, as the wire carries it (base64).
    pub fn public(&self) -> String {
        B64.encode(self.public.as_bytes())
    }

    pub fn public_bytes(&self) -> [u8; 32] {
        *self.public.as_bytes()
    }

    /// The run key shared with the holder of `peer` (base64), bound to `transcript`; `out` is
    /// the direction this end sends in.
    pub fn agree(
        &self,
        peer: &[u8; 32],
        transcript: &[u8],
        run: &str,
        out: Direction,
    ) -> Result<RunKey, SealError> {
        let shared = self.secret.diffie_hellman(&PublicKey::from(*peer));
        if !shared.was_contributory() {
            return Err(SealError::Agreement);
        }
        let prk = hkdf::Salt::new(hkdf::HKDF_SHA256, SALT).extract(shared.as_bytes());
        let info = [transcript];
        let okm = prk
            .expand(&info, &CHACHA20_POLY1305)
            .expect("32 bytes is within HKDF's bound");
        let key = LessSafeKey::new(UnboundKey::from(okm));
        Ok(RunKey {
            key,
            run: run.to_owned(),
            out,
            sent: 0,
            seen: None,
            partial: Vec::new(),
        })
    }
}

/// A public key as the wire carries it (base64 of 32 bytes).
pub fn public_key(text: &str) -> Result<[u8; 32], SealError> {
    if text.len() > 64 {
        return Err(SealError::Key);
    }
    let bytes = B64.decode(text).map_err(|_| SealError::Key)?;
    bytes.try_into().map_err(|_| SealError::Key)
}

/// One sealed message (or fragment) of a run: counter, continuation flag, ciphertext with its
/// tag (base64 where it travels in JSON, a lane's items).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sealed {
    pub run: String,
    /// The sender's counter in this direction: 0, 1, 2, ... for the run's life.
    pub n: u64,
    /// The message continues in fragment n + 1.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub more: bool,
    #[serde(rename = "box", with = "base64_text")]
    pub sealed: Vec<u8>,
}

/// Bytes as base64 text in JSON.
mod base64_text {
    use super::B64;
    use base64::Engine;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(bytes: &[u8], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&B64.encode(bytes))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u8>, D::Error> {
        let text = std::borrow::Cow::<'de, str>::deserialize(d)?;
        B64.decode(text.as_bytes())
            .map_err(serde::de::Error::custom)
    }
}

/// A run's key at one end, with its counters: what it sent and what it took.
pub struct RunKey {
    key: LessSafeKey,
    run: String,
    out: Direction,
    /// The counter of the next message sent.
    sent: u64,
    /// The counter of the last fragment taken.
    seen: Option<u64>,
    /// A message's fragments taken so far.
    partial: Vec<u8>,
}

impl RunKey {
    fn nonce(dir: Direction, n: u64) -> Nonce {
        let mut bytes = [0u8; 12];
        bytes[0] = dir as u8;
        bytes[4..].copy_from_slice(&n.to_be_bytes());
        Nonce::assume_unique_for_key(bytes)
    }

    /// The associated data: the frame's header as it travels ([`header`]), then the direction.
    /// Every byte before a hello is authenticated: nobody can re-mark a frame `more`, or add or
    /// strip the hello flag, and have it open.
    fn aad(run: &str, dir: Direction, n: u64, flags: u8) -> Vec<u8> {
        let mut ad = header(run, n, flags, 1);
        ad.push(dir as u8);
        ad
    }

    /// Seals `plaintext` as one message: one fragment, or several if it is long.
    pub fn seal(&mut self, plaintext: &[u8]) -> Vec<Sealed> {
        self.seal_message(plaintext, false)
    }

    /// As [`Self::seal`], the first fragment's frame carrying a hello when `hello` (the flag
    /// is authenticated, so the frame must then carry one).
    pub fn seal_message(&mut self, plaintext: &[u8], hello: bool) -> Vec<Sealed> {
        let chunks: Vec<&[u8]> = if plaintext.is_empty() {
            vec![plaintext]
        } else {
            plaintext.chunks(FRAGMENT).collect()
        };
        let last = chunks.len() - 1;
        chunks
            .into_iter()
            .enumerate()
            .map(|(i, chunk)| self.seal_fragment(chunk, flags(i < last, hello && i == 0)))
            .collect()
    }

    /// Seals `plaintext`, short enough for one fragment (a step's message).
    pub fn seal_one(&mut self, plaintext: &[u8]) -> Sealed {
        debug_assert!(plaintext.len() <= FRAGMENT);
        self.seal_fragment(plaintext, 0)
    }

    fn seal_fragment(&mut self, chunk: &[u8], flags: u8) -> Sealed {
        let n = self.sent;
        self.sent += 1;
        let mut buf = Vec::with_capacity(chunk.len() + CHACHA20_POLY1305.tag_len());
        buf.extend_from_slice(chunk);
        self.key
            .seal_in_place_append_tag(
                Self::nonce(self.out, n),
                Aad::from(Self::aad(&self.run, self.out, n, flags)),
                &mut buf,
            )
            .expect("a fragment is far below ChaCha20-Poly1305's limit");
        Sealed {
            run: self.run.clone(),
            n,
            more: flags & MORE != 0,
            sealed: buf,
        }
    }

    /// As [`Self::open`] for a side that never sends fragments (a master, and a controller once
    /// its plan is sent): a fragment is refused before it is opened, so it is never held and
    /// uses up no counter.
    pub fn open_whole(&mut self, s: &Sealed) -> Result<Vec<u8>, SealError> {
        if s.more {
            return Err(SealError::Fragment);
        }
        // A frame without `more` always completes its message (or fails to open).
        self.open(s)?.ok_or(SealError::Fragment)
    }

    /// Opens a fragment from the other end (one whose frame carries no hello): the whole
    /// message once its last fragment is in, None while more are to come. A fragment that does
    /// not open, repeats or precedes one already taken is refused and changes nothing.
    pub fn open(&mut self, s: &Sealed) -> Result<Option<Vec<u8>>, SealError> {
        self.open_fragment(s, false)
    }

    /// As [`Self::open`] for the frame that carried the other end's hello (its first).
    pub fn open_with_hello(&mut self, s: &Sealed) -> Result<Option<Vec<u8>>, SealError> {
        self.open_fragment(s, true)
    }

    fn open_fragment(&mut self, s: &Sealed, hello: bool) -> Result<Option<Vec<u8>>, SealError> {
        let dir = match self.out {
            Direction::ToController => Direction::ToMaster,
            Direction::ToMaster => Direction::ToController,
        };
        if let Some(seen) = self.seen {
            if s.n <= seen {
                return Err(SealError::Replay { got: s.n, seen });
            }
        }
        if s.run != self.run || s.sealed.len() > crate::MAX_MESSAGE {
            return Err(SealError::Open);
        }
        let mut buf = s.sealed.clone();
        let plain = self
            .key
            .open_in_place(
                Self::nonce(dir, s.n),
                Aad::from(Self::aad(&self.run, dir, s.n, flags(s.more, hello))),
                &mut buf,
            )
            .map_err(|_| SealError::Open)?;
        // Authentic from here on.
        let follows = self.seen.map_or(s.n == 0, |seen| s.n == seen + 1);
        let previous = self.seen.unwrap_or(0);
        self.seen = Some(s.n);
        if !self.partial.is_empty() && !follows {
            self.partial.clear();
            return Err(SealError::Gap {
                got: s.n,
                seen: previous,
            });
        }
        if self.partial.len() + plain.len() > MAX_SEALED {
            self.partial.clear();
            return Err(SealError::TooLarge);
        }
        if !s.more && self.partial.is_empty() {
            return Ok(Some(plain.to_vec()));
        }
        self.partial.extend_from_slice(plain);
        if s.more {
            Ok(None)
        } else {
            Ok(Some(std::mem::take(&mut self.partial)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair() -> (RunKey, RunKey) {
        let (m, c) = (Ephemeral::new(), Ephemeral::new());
        let t = transcript("r1", "c1", &m.public_bytes(), &c.public_bytes());
        let master = m
            .agree(&c.public_bytes(), &t, "r1", Direction::ToController)
            .unwrap();
        let controller = c
            .agree(&m.public_bytes(), &t, "r1", Direction::ToMaster)
            .unwrap();
        (master, controller)
    }

    #[test]
    fn a_frame_re_marked_in_its_flags_does_not_open_and_its_genuine_copy_does() {
        let (mut master, mut controller) = pair();
        let genuine = master.seal_one(b"measurement 0");
        let re_marked = Sealed {
            more: true,
            ..genuine.clone()
        };
        assert_eq!(controller.open_whole(&re_marked), Err(SealError::Fragment));
        // Where fragments are taken, the flag is authenticated: the re-marked copy does not
        // open and uses up nothing, nor does the genuine one opened as if it carried a hello.
        assert_eq!(controller.open(&re_marked), Err(SealError::Open));
        assert_eq!(controller.open_with_hello(&genuine), Err(SealError::Open));
        assert_eq!(
            controller.open(&genuine).unwrap().unwrap(),
            b"measurement 0"
        );
        // A long message's last fragment re-marked `more`: refused, and the genuine one ends it.
        let text = vec![7u8; FRAGMENT + 1];
        let parts = controller.seal_message(&text, true);
        assert_eq!(master.open(&parts[0]), Err(SealError::Open));
        assert_eq!(master.open_with_hello(&parts[0]), Ok(None));
        let last = Sealed {
            more: true,
            ..parts[1].clone()
        };
        assert_eq!(master.open(&last), Err(SealError::Open));
        assert_eq!(master.open(&parts[1]).unwrap().unwrap(), text);
    }

    #[test]
    fn a_sealed_message_opens_once_at_the_other_end_only() {
        let (mut master, mut controller) = pair();
        let s = master.seal_one(b"measurement 0");
        assert_eq!(
            controller.open(&s).unwrap().as_deref(),
            Some(&b"measurement 0"[..])
        );
        // Replayed: refused.
        assert_eq!(
            controller.open(&s),
            Err(SealError::Replay { got: 0, seen: 0 })
        );
        // Reflected back to its sender: the direction differs, it does not open.
        let mut again = pair().0;
        assert_eq!(again.open(&s), Err(SealError::Open));
        // Tampered: a bit flipped in the box, or another run's name, does not open.
        let s1 = master.seal_one(b"measurement 1");
        let mut bad = s1.clone();
        bad.sealed[0] ^= 1;
        assert_eq!(controller.open(&bad), Err(SealError::Open));
        let mut other = s1.clone();
        other.run = "r2".into();
        assert_eq!(controller.open(&other), Err(SealError::Open));
        // A refused forgery changes nothing: the genuine message still opens.
        assert!(controller.open(&s1).unwrap().is_some());
        // A third party's key agreement with the master's public key gives another key.
        let (_, mut stranger) = pair();
        assert_eq!(stranger.open(&master.seal_one(b"x")), Err(SealError::Open));
    }

    #[test]
    fn the_largest_message_travels_in_fragments_that_each_fit_a_sample() {
        let (mut master, mut controller) = pair();
        let text: Vec<u8> = (0..3 * FRAGMENT + 17).map(|i| (i % 251) as u8).collect();
        let parts = controller.seal(&text);
        assert_eq!(parts.len(), 4);
        for p in &parts {
            let envelope = serde_json::to_vec(p).unwrap();
            assert!(
                envelope.len() + 2048 < crate::MAX_MESSAGE,
                "{}",
                envelope.len()
            );
        }
        let mut whole = None;
        for (i, p) in parts.iter().enumerate() {
            let got = master.open(p).unwrap();
            assert_eq!(got.is_some(), i == parts.len() - 1);
            whole = got.or(whole);
        }
        assert_eq!(whole.unwrap(), text);
        // A fragment missing: the message is dropped, not glued to the next.
        let parts = controller.seal(&text);
        assert!(master.open(&parts[0]).unwrap().is_none());
        assert_eq!(
            master.open(&parts[2]),
            Err(SealError::Gap {
                got: parts[2].n,
                seen: parts[0].n
            })
        );
        let next = controller.seal_one(b"after");
        assert_eq!(master.open(&next).unwrap().as_deref(), Some(&b"after"[..]));
    }

    #[test]
    fn keys_from_the_wire_are_checked() {
        assert_eq!(public_key("not base64!"), Err(SealError::Key));
        assert_eq!(public_key(&B64.encode([1u8; 31])), Err(SealError::Key));
        assert_eq!(public_key(&"A".repeat(1000)), Err(SealError::Key));
        let m = Ephemeral::new();
        assert_eq!(public_key(&m.public()).unwrap(), m.public_bytes());
        // The all-zero point gives no shared secret.
        assert!(matches!(
            m.agree(&[0u8; 32], b"t", "r", Direction::ToController),
            Err(SealError::Agreement)
        ));
    }
}
