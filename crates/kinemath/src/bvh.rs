//! BVH (Biovision Hierarchy) motion files: a reader ([`parse`], [`parse_with`]) and a
//! writer ([`write()`]).
//!
//! # What the reader accepts
//!
//! - Input is bytes. Tokens are separated by any ASCII whitespace (spaces, tabs, LF,
//!   CRLF, CR-only line ends, blank lines, trailing spaces); `{` and `}` are tokens of
//!   their own even without surrounding whitespace (`ROOT Hips{`, `}}`). A leading
//!   UTF-8 byte-order mark is skipped. Nothing needs to stand on its own line:
//!   `ROOT Hips {` or `OFFSET 0 0 0 CHANNELS 3 ...` are fine.
//! - Keywords (`HIERARCHY`, `ROOT`, `JOINT`, `End Site`, `OFFSET`, `CHANNELS`,
//!   `MOTION`, `Frames:`, `Frame Time:`) and channel labels are whole tokens, matched
//!   ASCII-case-insensitively. `Frames: N` and `Frames:N`, `Frame Time: t` and
//!   `Frame Time:t` are accepted.
//! - A joint name starts at the first non-blank character after `ROOT` or `JOINT`
//!   (normally on the same line) and runs to the end of that line or to the first
//!   brace, whichever comes first, without the surrounding ASCII whitespace: names may
//!   contain spaces (3ds Max Biped's `Bip01 L Thigh`), `ROOT Hips {` on one line names
//!   `Hips`, and names never contain braces or line breaks.
//! - Names are bytes in the file. When every name is valid UTF-8 they are decoded as
//!   UTF-8 ([`NameEncoding::Utf8`]); otherwise all names of the file are decoded as
//!   Latin-1 (ISO 8859-1, one byte per character, [`NameEncoding::Latin1`]), which is
//!   lossless, and [`write_bytes`] encodes them back byte for byte.
//! - A joint block holds `OFFSET x y z` (required) and optionally `CHANNELS n
//!   labels...`, in either order, then its children (`JOINT` blocks and `End Site`
//!   blocks), then `}`. `n` is 0 to 6; the labels are `Xposition`, `Yposition`,
//!   `Zposition`, `Xrotation`, `Yrotation`, `Zrotation`, in any order, each at most
//!   once, exactly `n` of them. A joint without children (no `End Site`) is fine.
//! - An `End Site { OFFSET x y z }` block becomes a [`Joint`] with no channels, flagged
//!   [`Joint::is_end_site`]. `End Site <name>` (the rest of the line after `Site`, up
//!   to a brace, trimmed) keeps that name. A plain `End Site` is named after its
//!   parent, `<parent>_end`; when that name is already taken by a joint or another
//!   end site of the file (wherever in the file), the first free of `<parent>_end_2`,
//!   `<parent>_end_3`, ... (plain end sites are named in file order, after all
//!   `ROOT` / `JOINT` and named `End Site` names are known). Generated names are
//!   therefore unique; names from the file may repeat and are kept as they are.
//! - Several `ROOT` hierarchies may follow each other; each root has no parent.
//! - Numbers follow the syntax of Rust's `str::parse::<f64>` and get the value it
//!   gives (the correctly rounded one; the `fast-float2` parser computes it):
//!   exponents (`1E-05`), a leading `+`, `-0`, `.5`, `5.` are fine. Non-finite values
//!   are rejected: the words `nan`, `inf`, `infinity` and literals that overflow
//!   `f64` (`1e400`).
//! - After `MOTION` come `Frames:` (a non-negative integer), `Frame Time:` (a finite,
//!   non-negative number, kept exactly as parsed) and the frame rows. Each non-blank
//!   line is one frame and must hold exactly one number per channel (blank lines are
//!   skipped). Rows start right after the frame-time value. The channels of a row are
//!   ordered by joint (file order), then by channel order within the joint.
//! - By default the number of rows must equal the `Frames:` count; with
//!   [`ReadOptions::accept_frame_count_mismatch`] the rows present are taken. When the
//!   hierarchy has no channels at all, rows are empty and the frame count comes from
//!   the header.
//! - Channel semantics: each joint's rotation is the product of the elementary
//!   rotations of its rotation channels in channel order, intrinsic (first channel
//!   leftmost), angles in degrees ([`Bvh::local_pose`]); position channels (on any
//!   joint) replace the matching components of that joint's `OFFSET` for that frame.
//!
//! A frame section of 512 KiB or more is read in parallel pieces split at line ends;
//! the values and the errors are the same as a sequential reading's (a section that
//! is not well formed is read again sequentially for the first error).
//!
//! The reader never panics and never recurses (nesting depth is limited only by
//! memory); it does not pre-allocate from the declared frame count beyond what the
//! input size can hold. Every error is an [`Error::Bvh`] with the 1-based line and
//! column (in characters; a tab counts as one) of the offending token — or of the end
//! of the input — and says what was expected and what was found.
//!
//! # Round trip
//!
//! For every `Bvh` returned by [`parse`], `parse(write_bytes(&bvh, &WriteOptions::default()))`
//! returns a `Bvh` identical to it, floats bit for bit, names and
//! [`Bvh::name_encoding`] included. More generally this holds for every `Bvh` that
//! passes [`Bvh::validate`]. ([`write()`] returns the same file as text; for UTF-8
//! names its bytes are those of [`write_bytes`].) Joints flagged as end sites are
//! written as `End Site` blocks: a plain `End Site` when the reader gives the name
//! back, otherwise `End Site <name>`. So, for a parsed file whose named `End Site`s
//! do not have names of the generated form for their parent (`<parent>_end`,
//! `<parent>_end_<k>`), exactly the plain ones are written plain and every `ROOT`,
//! `JOINT` and `End Site` line keeps its text (the writer normalises only the
//! layout: tab indentation, `{` on a line of its own). A joint can only be written
//! as an `End Site` if it has a
//! parent, no channels and no children, otherwise it is written as a `JOINT` (or
//! `ROOT`) and reads back as an ordinary joint.

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;

use crate::batch;
use crate::error::{Error, Result};
use crate::{quaternion, Quat, Vec3};

/// One animation channel of a joint: a translation or a rotation (in degrees) about
/// one axis of the joint's parent frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Translation along x; replaces `offset[0]`.
    Xposition,
    /// Translation along y; replaces `offset[1]`.
    Yposition,
    /// Translation along z; replaces `offset[2]`.
    Zposition,
    /// Rotation about x, in degrees.
    Xrotation,
    /// Rotation about y, in degrees.
    Yrotation,
    /// Rotation about z, in degrees.
    Zrotation,
}

impl Channel {
    /// All six channels, positions first.
    pub const ALL: [Channel; 6] = [
        Channel::Xposition,
        Channel::Yposition,
        Channel::Zposition,
        Channel::Xrotation,
        Channel::Yrotation,
        Channel::Zrotation,
    ];

    /// The label as written in BVH files, e.g. `"Zrotation"`; [`Channel::from_label`]
    /// maps it back.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// The channel of a label, ASCII-case-insensitively (`"Xrotation"`,
    /// `"XROTATION"`); `None` for anything else.
    #[must_use]
    pub fn from_label(label: &str) -> Option<Channel> {
        channel_from_bytes(label.as_bytes())
    }

    /// The axis, 0 = x, 1 = y, 2 = z.
    #[must_use]
    pub fn axis(self) -> usize {
        match self {
            Channel::Xposition | Channel::Xrotation => 0,
            Channel::Yposition | Channel::Yrotation => 1,
            Channel::Zposition | Channel::Zrotation => 2,
        }
    }

    /// Whether this is a rotation channel.
    #[must_use]
    pub fn is_rotation(self) -> bool {
        matches!(self, Channel::Xrotation | Channel::Yrotation | Channel::Zrotation)
    }
}

fn channel_from_bytes(label: &[u8]) -> Option<Channel> {
    // The axis letter, then the kind: two comparisons, not six.
    let (axis, kind) = label.split_first()?;
    let rotation = if kind.eq_ignore_ascii_case(b"rotation") {
        true
    } else if kind.eq_ignore_ascii_case(b"position") {
        false
    } else {
        return None;
    };
    Some(match (axis.to_ascii_lowercase(), rotation) {
        (b'x', false) => Channel::Xposition,
        (b'y', false) => Channel::Yposition,
        (b'z', false) => Channel::Zposition,
        (b'x', true) => Channel::Xrotation,
        (b'y', true) => Channel::Yrotation,
        (b'z', true) => Channel::Zrotation,
        _ => return None,
    })
}

/// One joint of the hierarchy (or one `End Site`).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The name from the file; for a plain `End Site`, the generated
    /// `<parent>_end` (or `<parent>_end_2`, ...; see the module documentation).
    pub name: String,
    /// Index of the parent joint in [`Bvh::joints`], always smaller than this joint's
    /// own index; `None` for a root.
    pub parent: Option<usize>,
    /// The `OFFSET`: translation from the parent joint, in the parent's frame.
    pub offset: Vec3,
    /// The channels in file order; this order is the column order in the motion data
    /// and, for the rotation channels, the rotation order.
    pub channels: Vec<Channel>,
    /// Whether this joint came from (and is written as) an `End Site` block. An end
    /// site has a parent, no channels and no children.
    pub is_end_site: bool,
}

/// A BVH file: hierarchy and motion. [`parse`] returns values that pass
/// [`Bvh::validate`], and for those `parse(write(&bvh, &WriteOptions::default()))`
/// gives back an identical `Bvh`.
///
/// The motion is any storage that reads as a slice: [`parse`] returns a
/// `Vec<f64>`; a `Bvh<&[f64]>` writes a caller's values without copying them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Bvh<M = Vec<f64>> {
    /// All joints, end sites included, in file order (a depth-first pre-order of the
    /// forest, roots in file order), so every parent comes before its children.
    pub joints: Vec<Joint>,
    /// Seconds per frame, exactly as parsed from `Frame Time:`.
    pub frame_time: f64,
    /// The number of frames.
    pub frames: usize,
    /// `frames * num_channels()` values, row-major: one row per frame, the columns are
    /// the channels of all joints in joint order, each joint's in channel order.
    /// Positions in file units, angles in degrees.
    pub motion: M,
    /// How the names are stored in the file: UTF-8, or Latin-1 when the file's names
    /// are not valid UTF-8. [`write_bytes`] encodes the names this way.
    pub name_encoding: NameEncoding,
}

/// The byte encoding of the joint names in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NameEncoding {
    /// UTF-8 (ASCII included): the reader's choice when every name is valid UTF-8.
    #[default]
    Utf8,
    /// Latin-1 (ISO 8859-1): byte `b` is the character `U+00b`. The reader's choice when
    /// some name is not valid UTF-8; decoding and encoding are exact inverses.
    Latin1,
}

/// Options of [`parse_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    /// Take the frame rows present even when their number differs from the `Frames:`
    /// count (then [`Bvh::frames`] is the number of rows). Off by default: a mismatch
    /// is an error.
    pub accept_frame_count_mismatch: bool,
}

/// Options of [`write()`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WriteOptions {
    /// Digits after the decimal point for offsets and motion values. `None` (the
    /// default) writes the shortest text that parses back to the identical `f64`.
    /// The frame time is always written exactly.
    pub decimals: Option<usize>,
}

/// Maximum indentation depth of the writer, in tabs: deeper joints are written with
/// this indentation, which keeps the output linear in the joint count for
/// pathologically deep chains.
const MAX_INDENT: usize = 64;

impl<M: AsRef<[f64]>> Bvh<M> {
    /// The total number of channels (the width of a motion row).
    #[must_use]
    pub fn num_channels(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// The column of each joint's first channel in a motion row (one entry per joint;
    /// joints without channels get the column where their channels would start).
    #[must_use]
    pub fn channel_offsets(&self) -> Vec<usize> {
        let mut start = 0;
        self.joints
            .iter()
            .map(|j| {
                let s = start;
                start += j.channels.len();
                s
            })
            .collect()
    }

    /// The rotation order of a joint: the axes of its rotation channels in channel
    /// order, e.g. `"ZXY"`; `""` when it has none.
    ///
    /// # Panics
    /// If `joint >= self.joints.len()`.
    #[must_use]
    pub fn rotation_order(&self, joint: usize) -> String {
        self.joints[joint]
            .channels
            .iter()
            .filter(|c| c.is_rotation())
            .map(|c| ['X', 'Y', 'Z'][c.axis()])
            .collect()
    }

    /// Decodes the motion into local joint transforms: for frame `f` and joint `j`,
    /// entry `f * joints.len() + j` of the first vector is the local rotation
    /// `[x, y, z, w]` and of the second the local translation ([`decode_pose`]).
    ///
    /// # Panics
    /// If `motion.len() != frames * num_channels()`, or if `frames * joints.len()`
    /// entries cannot be allocated.
    #[must_use]
    pub fn local_pose(&self) -> (Vec<Quat>, Vec<Vec3>) {
        let nch = self.num_channels();
        assert!(
            self.frames.checked_mul(nch) == Some(self.motion.as_ref().len()),
            "Bvh::local_pose: motion has {} values, expected frames ({}) * channels ({nch})",
            self.motion.as_ref().len(),
            self.frames
        );
        let total = self
            .frames
            .checked_mul(self.joints.len())
            .expect("Bvh::local_pose: frames * joints overflows usize");
        let mut rotations = vec![quaternion::IDENTITY; total];
        let mut translations = vec![[0.0; 3]; total];
        decode_pose(
            &self.joints,
            self.motion.as_ref(),
            rotations.as_flattened_mut(),
            translations.as_flattened_mut(),
        )
        .expect("lengths checked above");
        (rotations, translations)
    }

    /// Checks that `parse(write_bytes(self))` reproduces `self` exactly, i.e. that
    /// `self` looks like something [`parse`] returns: at least one joint; names
    /// non-empty, without line breaks or braces and without leading or trailing
    /// whitespace (inner spaces are fine; names may repeat); each parent before its
    /// child and the joints in depth-first pre-order; at most one of each channel per
    /// joint; every end site has a parent, no channels and no children;
    /// `motion.len() == frames * num_channels()`; all offsets and motion values
    /// finite; the frame time finite and non-negative; and [`NameEncoding::Latin1`]
    /// only where the reader would detect it (see [`Bvh::written_name_encoding`]).
    /// Returns [`Error::InvalidArgument`] describing the first violation.
    pub fn validate(&self) -> Result<()> {
        let bad = |msg: String| Err(Error::InvalidArgument(format!("invalid Bvh: {msg}")));
        if self.joints.is_empty() {
            return bad("no joints".into());
        }
        let mut has_child = vec![false; self.joints.len()];
        let mut path: Vec<usize> = Vec::new();
        for (i, j) in self.joints.iter().enumerate() {
            if !is_writable_name(&j.name) {
                return bad(format!(
                    "joint {i}: name {:?} is empty, has leading or trailing whitespace, \
                     or contains a line break or a brace",
                    j.name
                ));
            }
            match j.parent {
                None => path.clear(),
                Some(p) => {
                    if p >= i {
                        return bad(format!("joint {i}: parent {p} does not come before it"));
                    }
                    while path.last().is_some_and(|&top| top != p) {
                        path.pop();
                    }
                    if path.is_empty() {
                        return bad(format!("joint {i}: joints are not in depth-first pre-order"));
                    }
                    has_child[p] = true;
                }
            }
            path.push(i);
            for (k, c) in j.channels.iter().enumerate() {
                if j.channels[..k].contains(c) {
                    return bad(format!("joint {i}: duplicate channel {}", c.label()));
                }
            }
            if !j.offset.iter().all(|v| v.is_finite()) {
                return bad(format!("joint {i}: non-finite offset"));
            }
            if j.is_end_site && (j.parent.is_none() || !j.channels.is_empty()) {
                return bad(format!("end site {i}: needs a parent and no channels"));
            }
        }
        if let Some(i) =
            (0..self.joints.len()).find(|&i| has_child[i] && self.joints[i].is_end_site)
        {
            return bad(format!("end site {i} has children"));
        }
        let nch = self.num_channels();
        let motion = self.motion.as_ref();
        if self.frames.checked_mul(nch) != Some(motion.len()) {
            return bad(format!(
                "motion has {} values, expected frames ({}) * channels ({nch})",
                motion.len(),
                self.frames
            ));
        }
        // A vectorised test first; the position only when something is not finite.
        let finite = |c: &[f64]| c.iter().fold(true, |all, v| all & v.is_finite());
        if !motion.chunks(256).all(finite) {
            let k = motion.iter().position(|v| !v.is_finite()).unwrap_or_default();
            return bad(format!("non-finite motion value at index {k}"));
        }
        if !(self.frame_time.is_finite() && self.frame_time >= 0.0) {
            return bad(format!("frame time {} is not finite and non-negative", self.frame_time));
        }
        if self.name_encoding != self.written_name_encoding() {
            return bad("name_encoding is Latin1, but some name has a character above U+00FF or \
                 the Latin-1 bytes of all names are valid UTF-8 (which reads back as UTF-8)"
                .into());
        }
        Ok(())
    }

    /// The encoding [`write_bytes`] uses for the names: [`Bvh::name_encoding`] when it
    /// is [`NameEncoding::Latin1`], every name character is at most U+00FF and the
    /// Latin-1 bytes of some name are not valid UTF-8 (so that the reader detects
    /// Latin-1 again); [`NameEncoding::Utf8`] otherwise, which keeps every name
    /// intact too.
    #[must_use]
    pub fn written_name_encoding(&self) -> NameEncoding {
        let latin1_readable = || {
            let names = || self.joints.iter().map(|j| j.name.as_str());
            names().all(|n| n.chars().all(|c| u32::from(c) <= 0xFF))
                && names().any(|n| std::str::from_utf8(&latin1_bytes(n)).is_err())
        };
        match self.name_encoding {
            NameEncoding::Latin1 if latin1_readable() => NameEncoding::Latin1,
            _ => NameEncoding::Utf8,
        }
    }
}

/// Joints of a pose whose rotation channels are about the same axes in the same
/// order, for the channel codecs ([`decode_pose`], [`encode_pose`]): the axes, and
/// per joint of the group its index and the columns of its rotation channels (in a
/// motion row, `axes.len()` per joint).
struct OrderGroup {
    axes: Vec<usize>,
    joints: Vec<usize>,
    columns: Vec<usize>,
}

/// The joints of `channels` grouped by the axes of their rotation channels, in order
/// of first appearance (joints without rotation channels form the group with no axes).
fn order_groups<'a>(channels: impl Iterator<Item = &'a [Channel]>) -> Vec<OrderGroup> {
    let mut groups: Vec<OrderGroup> = Vec::new();
    let (mut column, mut axes) = (0, Vec::new());
    for (j, ch) in channels.enumerate() {
        axes.clear();
        axes.extend(ch.iter().filter(|c| c.is_rotation()).map(|c| c.axis()));
        let g = match groups.iter().position(|g| g.axes == axes) {
            Some(g) => g,
            None => {
                let axes = axes.clone();
                groups.push(OrderGroup { axes, joints: Vec::new(), columns: Vec::new() });
                groups.len() - 1
            }
        };
        groups[g].joints.push(j);
        for c in ch {
            if c.is_rotation() {
                groups[g].columns.push(column);
            }
            column += 1;
        }
    }
    groups
}

/// Runs `block(first_frame, out_block)` over blocks of frames of `out` (`width`
/// numbers per frame) for a skeleton of `joints` joints: [`batch::for_frame_blocks`],
/// blocks whose gathered angles and quaternions stay in the cache, in parallel when
/// `frames * joints` reaches [`batch::PAR_THRESHOLD`].
fn per_block<F>(out: &mut [f64], width: usize, joints: usize, block: F)
where
    F: Fn(usize, &mut [f64]) + Sync,
{
    if width == 0 {
        return;
    }
    batch::for_frame_blocks(
        joints,
        out.len() / width * joints,
        |bf| out.chunks_mut(bf * width),
        block,
    );
}

/// For the decoders: the joint count, the channels per row and the frame count of
/// `motion` (without channels: of `out`), with `out` (`width` numbers per joint-frame)
/// checked to hold those frames; `None` without joints. [`Error::Length`] when
/// `motion` is not a whole number of rows, [`Error::OutputLength`] for `out`.
fn decode_frames(
    joints: &[Joint],
    motion: &[f64],
    out: &[f64],
    width: usize,
) -> Result<Option<(usize, usize, usize)>> {
    let nj = joints.len();
    if nj == 0 {
        return Ok(None);
    }
    let nch: usize = joints.iter().map(|j| j.channels.len()).sum();
    let frames = if nch == 0 {
        out.len() / (width * nj)
    } else if !motion.len().is_multiple_of(nch) {
        return Err(Error::Length { what: "motion", len: motion.len(), width: nch });
    } else {
        motion.len() / nch
    };
    crate::skeleton::check_output(out, frames * nj * width)?;
    Ok(Some((nj, nch, frames)))
}

/// Decodes channel values (`F * C`, row-major, the channels of `joints` in order)
/// into local joint transforms: rotations (`F * J * 4`, `[x, y, z, w]`) and
/// translations (`F * J * 3`), frame-major.
///
/// A joint's rotation is `R_c1(a1) R_c2(a2) ...` over its rotation channels in channel
/// order (intrinsic, first channel leftmost; angles in degrees), the identity without
/// rotation channels: up to three channels are the intrinsic Euler sequence of their
/// axes, decoded by the vectorised kernel of [`crate::rotation::from_euler_batch`]
/// (half-angle sines and cosines of [`crate::fastmath::sin_cos`], within 2 ulp; the
/// quaternion within a few ulp of the exact product). Its translation is its `offset`
/// with the components that have a position channel replaced by that channel's value
/// ([`decode_translations`]). Only `channels` and `offset` of the joints are read.
/// Runs in parallel over blocks of frames for large inputs.
///
/// # Errors
/// [`Error::Length`] when `motion` is not a whole number of rows, [`Error::OutputLength`]
/// for outputs that do not hold its frames.
pub fn decode_pose(
    joints: &[Joint],
    motion: &[f64],
    rotations: &mut [f64],
    translations: &mut [f64],
) -> Result<()> {
    let Some((nj, nch, frames)) = decode_frames(joints, motion, rotations, 4)? else {
        return Ok(());
    };
    crate::skeleton::check_output(translations, frames * nj * 3)?;
    decode_translations(joints, motion, translations)?;
    let groups = order_groups(joints.iter().map(|j| &j.channels[..]));
    per_block(rotations, 4 * nj, nj, |f0, out| {
        let nf = out.len() / (4 * nj);
        let rows = &motion[f0 * nch..(f0 + nf) * nch];
        let (mut angles, mut quats) = (Vec::new(), Vec::new());
        for g in &groups {
            if g.axes.is_empty() {
                for f in 0..nf {
                    for &j in &g.joints {
                        out[4 * (f * nj + j)..4 * (f * nj + j) + 4]
                            .copy_from_slice(&quaternion::IDENTITY);
                    }
                }
                continue;
            }
            group_rotations(g, rows, nch, &mut angles, &mut quats);
            let mut src = quats.chunks_exact(4);
            for f in 0..nf {
                for &j in &g.joints {
                    let k = 4 * (f * nj + j);
                    out[k..k + 4].copy_from_slice(src.next().expect("one per joint-frame"));
                }
            }
        }
    });
    Ok(())
}

/// The local rotations of the joints of group `g` (which has rotation channels) in
/// the frame rows `rows` (`nch` values each): `quats` is set to 4 numbers per frame
/// and joint of the group, frame-major, the group's joints in order; `angles` is
/// scratch. Up to three channels are the intrinsic Euler sequence of their axes,
/// decoded by the vectorised kernel of [`crate::rotation::from_euler_batch`]; more
/// (a repeated axis, which [`Bvh::validate`] rejects) the product of the elementary
/// rotations.
fn group_rotations(
    g: &OrderGroup,
    rows: &[f64],
    nch: usize,
    angles: &mut Vec<f64>,
    quats: &mut Vec<f64>,
) {
    let scale = std::f64::consts::PI / 180.0;
    let n = g.axes.len();
    angles.clear();
    for row in rows.chunks_exact(nch) {
        angles.extend(g.columns.iter().map(|&c| row[c]));
    }
    quats.clear();
    quats.resize(angles.len() / n * 4, 0.0);
    if n <= 3 {
        let mut axes = [0; 3];
        axes[..n].copy_from_slice(&g.axes);
        let seq = crate::euler::EulerSeq { axes, len: n, intrinsic: true };
        crate::rotation::from_euler_batch(&seq, angles, quats, scale).expect("lengths match");
    } else {
        for (a, q) in angles.chunks_exact(n).zip(quats.chunks_exact_mut(4)) {
            let mut p = quaternion::IDENTITY;
            for (&axis, &x) in g.axes.iter().zip(a) {
                let (s, c) = crate::fastmath::sin_cos(0.5 * x * scale);
                let mut e = [0.0, 0.0, 0.0, c];
                e[axis] = s;
                p = quaternion::mul(&p, &e);
            }
            q.copy_from_slice(&p);
        }
    }
}

/// Forward kinematics straight from channel values (`F * C`): the global positions
/// (`F * J * 3`) and rotations (`F * J * 4`) of [`decode_pose`] followed by
/// [`crate::skeleton::forward_kinematics`] with `parents` (`J`), bit for bit (a NaN
/// may differ in sign), one block of frames at a time: the block's local rotations
/// are decoded group by group (the joints of one rotation order together, as
/// [`decode_pose`] does) into buffers that stay in the cache, and the
/// forward-kinematics loop reads them there and forms each local translation (the
/// offset with the position channels put in) as it goes. Blocks run in parallel for
/// large inputs ([`batch::for_frame_blocks`]).
///
/// # Errors
/// Those of [`decode_pose`] and of the parents' check ([`crate::skeleton::check_parents`]);
/// [`Error::Shape`] when `parents` and `joints` differ in length.
pub fn forward_kinematics(
    joints: &[Joint],
    parents: &[i64],
    motion: &[f64],
    positions: &mut [f64],
    rotations: &mut [f64],
) -> Result<()> {
    crate::skeleton::check_parents(parents)?;
    crate::skeleton::check_shape("parents", parents.len(), &[joints.len()])?;
    let Some((nj, nch, frames)) = decode_frames(joints, motion, rotations, 4)? else {
        return Ok(());
    };
    crate::skeleton::check_output(positions, frames * nj * 3)?;
    let groups = order_groups(joints.iter().map(|j| &j.channels[..]));
    // Per joint: where its rotation is in a block's group buffers (group, index in the
    // group, group size), or `None` for the identity; and its position channels.
    let mut source = vec![None; nj];
    for (g, group) in groups.iter().enumerate().filter(|(_, g)| !g.axes.is_empty()) {
        for (k, &j) in group.joints.iter().enumerate() {
            source[j] = Some((g, k, group.joints.len()));
        }
    }
    let position_channels = position_channels(joints.iter().map(|j| &j.channels[..]));
    batch::for_frame_blocks(
        nj,
        frames * nj,
        |bf| positions.chunks_mut(3 * nj * bf).zip(rotations.chunks_mut(4 * nj * bf)),
        |first, (p, r): (&mut [f64], &mut [f64])| {
            let nf = r.len() / (4 * nj);
            let rows = &motion[first * nch..(first + nf) * nch];
            let mut angles = Vec::new();
            let mut quats = vec![Vec::new(); groups.len()];
            for (g, q) in groups.iter().zip(&mut quats).filter(|(g, _)| !g.axes.is_empty()) {
                group_rotations(g, rows, nch, &mut angles, q);
            }
            let frames = p.chunks_exact_mut(3 * nj).zip(r.chunks_exact_mut(4 * nj));
            for (f, (pos, rot)) in frames.enumerate() {
                let row = &rows[f * nch..(f + 1) * nch];
                let (pos, rot) = (pos.as_chunks_mut::<3>().0, rot.as_chunks_mut::<4>().0);
                for i in 0..nj {
                    let q = match source[i] {
                        Some((g, k, n)) => {
                            let at = 4 * (f * n + k);
                            let q = &quats[g][at..at + 4];
                            [q[0], q[1], q[2], q[3]]
                        }
                        None => quaternion::IDENTITY,
                    };
                    let mut t = joints[i].offset;
                    for &(axis, column) in &position_channels[i] {
                        t[axis] = row[column];
                    }
                    (rot[i], pos[i]) = match parents[i] {
                        p if p < 0 => (q, t),
                        p => {
                            crate::skeleton::chain_step(&rot[p as usize], &pos[p as usize], &q, &t)
                        }
                    };
                }
            }
        },
    );
    Ok(())
}

/// The translations of [`decode_pose`] alone (`F * J * 3`), without decoding any
/// rotation: each joint's `offset` with the components that have a position channel
/// replaced by that channel's value. Runs in parallel over frames for large inputs.
///
/// # Errors
/// [`Error::Length`] when `motion` is not a whole number of rows, [`Error::OutputLength`]
/// for an output that does not hold its frames.
pub fn decode_translations(
    joints: &[Joint],
    motion: &[f64],
    translations: &mut [f64],
) -> Result<()> {
    let Some((nj, nch, _)) = decode_frames(joints, motion, translations, 3)? else {
        return Ok(());
    };
    // The offsets as a frame's template, and the (template index, column) of every
    // position channel, which replace their components in each frame.
    let template: Vec<f64> = joints.iter().flat_map(|j| j.offset).collect();
    let per_joint = position_channels(joints.iter().map(|j| &j.channels[..]));
    let positions: Vec<(usize, usize)> = (per_joint.iter().enumerate())
        .flat_map(|(j, p)| p.iter().map(move |&(axis, column)| (3 * j + axis, column)))
        .collect();
    per_block(translations, 3 * nj, nj, |f0, out| {
        for (f, frame) in out.chunks_exact_mut(3 * nj).enumerate() {
            frame.copy_from_slice(&template);
            if !positions.is_empty() {
                let row = &motion[(f0 + f) * nch..(f0 + f + 1) * nch];
                for &(k, col) in &positions {
                    frame[k] = row[col];
                }
            }
        }
    });
    Ok(())
}

/// Per joint (given by its channels), `(component, column)` of each of its position
/// channels (the column in a row of channel values).
fn position_channels<'a>(
    channels: impl Iterator<Item = &'a [Channel]>,
) -> Vec<Vec<(usize, usize)>> {
    let mut column = 0;
    let mut per_joint = Vec::new();
    for ch in channels {
        let mut positions = Vec::new();
        for c in ch {
            if !c.is_rotation() {
                positions.push((c.axis(), column));
            }
            column += 1;
        }
        per_joint.push(positions);
    }
    per_joint
}

/// The inverse of [`Bvh::local_pose`]: channel values (`F * C`, row-major, joints in
/// order, each joint's channels in order) that decode to the local rotations
/// (`F * J * 4`, unit) and translations (`F * J * 3`) of a pose, for joints whose
/// channels are `channels[j]`.
///
/// A joint's rotation channels (none or three, about distinct consecutive axes) get
/// the intrinsic Euler angles in their order, in degrees ([`crate::euler::from_quat`],
/// run by the vectorised kernel of [`crate::rotation::to_euler_batch`]: in a gimbal
/// lock the third angle is zero; decoding gives the rotation back to rounding, up to
/// sign, everywhere); its position channels get the matching components of the
/// translation. The rotation of a joint without rotation channels and the translation
/// components without a position channel are not written (they decode to the identity
/// and the joint's offset). Runs in parallel over blocks of frames for large inputs.
///
/// # Errors
/// [`Error::InvalidArgument`] for a joint with one or two rotation channels,
/// [`Error::InvalidSequence`] (the message of [`crate::euler::EulerSeq::parse`]) for
/// three whose consecutive axes repeat, [`Error::Length`] / [`Error::Shape`] for
/// inputs that do not hold whole frames of the pose, [`Error::OutputLength`] for
/// `values`.
pub fn encode_pose(
    channels: &[Vec<Channel>],
    rotations: &[f64],
    translations: &[f64],
    values: &mut [f64],
) -> Result<()> {
    let nj = channels.len();
    let nch: usize = channels.iter().map(Vec::len).sum();
    let groups = order_groups(channels.iter().map(Vec::as_slice));
    let mut seqs = Vec::with_capacity(groups.len());
    for g in &groups {
        let order: String = g.axes.iter().map(|&a| ['X', 'Y', 'Z'][a]).collect();
        seqs.push(match g.axes.len() {
            0 => None,
            3 => Some(crate::euler::EulerSeq::parse(&order)?),
            n => {
                return Err(Error::InvalidArgument(format!(
                "joint {}: {n} rotation channels ({order}); a rotation is encoded in none or three",
                g.joints[0]
            )))
            }
        });
    }
    let positions = position_channels(channels.iter().map(Vec::as_slice));
    if nj == 0 {
        return Ok(());
    }
    if !rotations.len().is_multiple_of(4 * nj) {
        return Err(Error::Length { what: "rotations", len: rotations.len(), width: 4 * nj });
    }
    let frames = rotations.len() / (4 * nj);
    crate::skeleton::check_shape("translations", translations.len(), &[frames, nj, 3])?;
    crate::skeleton::check_output(values, frames * nch)?;
    if nch == 0 {
        return Ok(());
    }
    let degrees = 180.0 / std::f64::consts::PI;
    per_block(values, nch, nj, |f0, out| {
        let nf = out.len() / nch;
        let (mut quats, mut angles) = (Vec::new(), Vec::new());
        for (g, seq) in groups.iter().zip(&seqs) {
            let Some(seq) = seq else { continue };
            quats.clear();
            for f in f0..f0 + nf {
                for &j in &g.joints {
                    let k = 4 * (f * nj + j);
                    quats.extend_from_slice(&rotations[k..k + 4]);
                }
            }
            angles.resize(quats.len() / 4 * 3, 0.0);
            crate::rotation::to_euler_batch(seq, &quats, &mut angles, degrees)
                .expect("three axes, lengths match");
            let mut src = angles.iter();
            for row in out.chunks_exact_mut(nch) {
                for &c in &g.columns {
                    row[c] = *src.next().expect("three per joint-frame");
                }
            }
        }
        for (f, row) in out.chunks_exact_mut(nch).enumerate() {
            for (j, p) in positions.iter().enumerate() {
                for &(axis, c) in p {
                    row[c] = translations[3 * ((f0 + f) * nj + j) + axis];
                }
            }
        }
    });
    Ok(())
}

/// The Latin-1 bytes of `s`; characters above U+00FF (which Latin-1 cannot hold)
/// become `?`.
fn latin1_bytes(s: &str) -> Vec<u8> {
    s.chars().map(|c| u8::try_from(u32::from(c)).unwrap_or(b'?')).collect()
}

// ---------------------------------------------------------------------------------
// Reader
// ---------------------------------------------------------------------------------

/// Parses a BVH file with the default [`ReadOptions`] (a frame-count mismatch is an
/// error). See the module documentation for the accepted syntax; every error is an
/// [`Error::Bvh`] with line and column. `parse(write(&b, ..))` reproduces `b`.
///
/// # Examples
/// ```
/// use kinemath::bvh::{parse, Channel};
/// let file = b"HIERARCHY\nROOT Hips\n{\n  OFFSET 0 1 0\n  CHANNELS 1 Zrotation\n\
///              End Site\n  {\n    OFFSET 1 0 0\n  }\n}\nMOTION\nFrames: 2\n\
///              Frame Time: 0.5\n0\n90\n";
/// let bvh = parse(file).unwrap();
/// assert_eq!(bvh.joints.len(), 2); // Hips and its end site "Hips_end"
/// assert_eq!(bvh.joints[1].name, "Hips_end");
/// assert_eq!(bvh.joints[0].channels, [Channel::Zrotation]);
/// assert_eq!((bvh.frames, bvh.frame_time, bvh.motion.as_slice()), (2, 0.5, &[0.0, 90.0][..]));
/// // a malformed file: the error has the line and column of the offending token
/// let err = parse(b"HIERARCHY\nROOT Hips\n{\n  OFFSET 0 x 0\n").unwrap_err();
/// assert!(matches!(err, kinemath::Error::Bvh { line: 4, column: 12, .. }), "{err}");
/// ```
pub fn parse(text: &[u8]) -> Result<Bvh> {
    parse_with(text, &ReadOptions::default())
}

/// Parses a BVH file with the given options; see [`parse`].
pub fn parse_with(text: &[u8], opts: &ReadOptions) -> Result<Bvh> {
    let mut p = Lexer::new(text);
    let raw = p.hierarchy()?;
    let (declared, count_at) = p.frame_count()?;
    let frame_time = p.frame_time()?;
    let nch = raw.iter().map(|j| j.channels.len()).sum();
    let (frames, motion) = read_rows(text, p.pos, nch, declared, count_at, opts)?;
    let (joints, name_encoding) = decode_names(raw);
    Ok(Bvh { joints, frame_time, frames, motion, name_encoding })
}

#[inline(always)]
fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\r' | 0x0b | 0x0c)
}

#[inline(always)]
fn is_brace(b: u8) -> bool {
    b == b'{' || b == b'}'
}

#[inline(always)]
fn is_line_end(b: u8) -> bool {
    b == b'\n' || b == b'\r'
}

/// Whether the reader reads `name` back unchanged after `ROOT`, `JOINT` or
/// `End Site`: non-empty, no leading or trailing whitespace, no line break, no brace.
fn is_writable_name(name: &str) -> bool {
    let b = name.as_bytes();
    match (b.first(), b.last()) {
        (Some(&first), Some(&last)) => {
            !is_space(first) && !is_space(last) && !b.iter().any(|&c| is_line_end(c) || is_brace(c))
        }
        _ => false,
    }
}

// ---------------------------------------------------------------------------------
// Names
// ---------------------------------------------------------------------------------

/// A joint as read, before its name is decoded: `name` is the bytes from the file,
/// `None` for a plain `End Site`.
struct RawJoint<'a> {
    name: Option<&'a [u8]>,
    parent: Option<usize>,
    offset: Vec3,
    channels: Vec<Channel>,
    is_end_site: bool,
}

/// The joints with decoded names, and the encoding: UTF-8 when every name from the
/// file is valid UTF-8, else Latin-1 for all of them. Plain end sites are then named
/// by [`EndSiteNamer`] in file order.
fn decode_names(raw: Vec<RawJoint>) -> (Vec<Joint>, NameEncoding) {
    let utf8 = raw.iter().filter_map(|j| j.name).all(|n| std::str::from_utf8(n).is_ok());
    let encoding = if utf8 { NameEncoding::Utf8 } else { NameEncoding::Latin1 };
    let decode = |n: &[u8]| match encoding {
        NameEncoding::Utf8 => String::from_utf8_lossy(n).into_owned(),
        NameEncoding::Latin1 => n.iter().map(|&b| char::from(b)).collect(),
    };
    let mut joints: Vec<Joint> = raw
        .iter()
        .map(|j| Joint {
            name: j.name.map(decode).unwrap_or_default(),
            parent: j.parent,
            offset: j.offset,
            channels: j.channels.clone(),
            is_end_site: j.is_end_site,
        })
        .collect();
    let plain: Vec<usize> = (0..raw.len()).filter(|&i| raw[i].name.is_none()).collect();
    if !plain.is_empty() {
        let mut namer = EndSiteNamer::new(
            raw.iter().zip(&joints).filter(|(r, _)| r.name.is_some()).map(|(_, j)| j.name.as_str()),
        );
        for i in plain {
            // A plain end site always has a parent (it is read inside a joint block).
            let parent = joints[i].parent.map_or("", |p| joints[p].name.as_str());
            joints[i].name = namer.name(parent);
        }
    }
    (joints, encoding)
}

/// Names plain `End Site`s: `<parent>_end`, or, when that name is taken, the first
/// free of `<parent>_end_2`, `<parent>_end_3`, ... Taken are the names given at
/// construction (those of the file's `ROOT`, `JOINT` and named `End Site`s) and the
/// names handed out before. The reader and the writer (which must know which names
/// the reader regenerates) share it. Amortised O(1) per name: the next suffix of each
/// base is remembered, and taken names only accumulate.
struct EndSiteNamer {
    taken: HashSet<String>,
    next_suffix: HashMap<String, usize>,
}

impl EndSiteNamer {
    fn new<'n>(taken: impl Iterator<Item = &'n str>) -> Self {
        EndSiteNamer { taken: taken.map(str::to_owned).collect(), next_suffix: HashMap::new() }
    }

    fn name(&mut self, parent: &str) -> String {
        let base = format!("{parent}_end");
        if self.taken.insert(base.clone()) {
            return base;
        }
        let k = self.next_suffix.entry(base).or_insert(2);
        loop {
            let candidate = format!("{parent}_end_{k}");
            *k += 1;
            if self.taken.insert(candidate.clone()) {
                return candidate;
            }
        }
    }
}

/// Whether `name` has the form of a generated end-site name under `parent`:
/// `<parent>_end` or `<parent>_end_<k>` with `k >= 2` written without leading zeros.
fn looks_generated(name: &str, parent: &str) -> bool {
    let Some(rest) = name.strip_prefix(parent).and_then(|r| r.strip_prefix("_end")) else {
        return false;
    };
    if rest.is_empty() {
        return true;
    }
    rest.strip_prefix('_').is_some_and(|k| {
        !k.starts_with('0')
            && k.bytes().all(|b| b.is_ascii_digit())
            && k.parse::<u64>().is_ok_and(|k| k >= 2)
    })
}

/// Which joints the writer writes as a plain `End Site`, given the joints it writes as
/// end sites (`as_end_site`) and the order in which it writes all joints: those whose
/// name the reader regenerates from that file. Starts from the end sites whose name
/// looks generated, simulates the reader (taken: all other names written) and drops
/// the mismatches until none is left; should that take more than a few rounds
/// (contrived duplicate names), every end site is written with its name, which is
/// always read back exactly.
fn plain_end_sites<M>(bvh: &Bvh<M>, order: &[usize], as_end_site: &[bool]) -> Vec<bool> {
    const ROUNDS: usize = 8;
    let joints = &bvh.joints;
    let parent_name = |j: usize| joints[j].parent.map_or("", |p| joints[p].name.as_str());
    let mut plain: Vec<bool> = (0..joints.len())
        .map(|j| as_end_site[j] && looks_generated(&joints[j].name, parent_name(j)))
        .collect();
    for _ in 0..ROUNDS {
        if !plain.iter().any(|&p| p) {
            return plain;
        }
        let mut namer = EndSiteNamer::new(
            order.iter().filter(|&&j| !plain[j]).map(|&j| joints[j].name.as_str()),
        );
        let mut mismatch = false;
        for &j in order {
            if plain[j] && namer.name(parent_name(j)) != joints[j].name {
                plain[j] = false;
                mismatch = true;
            }
        }
        if !mismatch {
            return plain;
        }
    }
    vec![false; joints.len()]
}

/// A finite `f64` from a token, or `None`: the value and the accepted syntax of
/// `str::parse::<f64>` (checked against it in the tests).
#[inline]
fn parse_f64(token: &[u8]) -> Option<f64> {
    let v: f64 = fast_float2::parse(token).ok()?;
    v.is_finite().then_some(v)
}

/// The 1-based line and column (in characters) of byte `pos`; `\n`, `\r\n` and a lone
/// `\r` each end a line.
fn locate(text: &[u8], pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let mut line = 1;
    let mut line_start = if text.starts_with(BOM) { BOM.len().min(pos) } else { 0 };
    let mut i = 0;
    while i < pos {
        match text[i] {
            b'\n' => {
                line += 1;
                line_start = i + 1;
            }
            b'\r' => {
                if i + 1 < pos && text[i + 1] == b'\n' {
                    i += 1;
                }
                line += 1;
                line_start = i + 1;
            }
            _ => {}
        }
        i += 1;
    }
    // Count characters, not bytes: skip UTF-8 continuation bytes.
    let column = text[line_start..pos].iter().filter(|&&b| b & 0xC0 != 0x80).count() + 1;
    (line, column)
}

fn error_at(text: &[u8], pos: usize, message: String) -> Error {
    let (line, column) = locate(text, pos);
    Error::Bvh { line, column, message }
}

/// A token for error messages: lossily decoded, shortened if long.
fn show(token: &[u8]) -> String {
    const MAX: usize = 40;
    let s = String::from_utf8_lossy(token);
    if s.chars().count() > MAX {
        format!("{}...", s.chars().take(MAX).collect::<String>())
    } else {
        s.into_owned()
    }
}

const BOM: &[u8] = b"\xEF\xBB\xBF";

#[derive(Clone, Copy)]
struct Token<'a> {
    text: &'a [u8],
    start: usize,
}

impl Token<'_> {
    fn is(&self, keyword: &str) -> bool {
        self.text.eq_ignore_ascii_case(keyword.as_bytes())
    }

    /// The rest of the token after `prefix` (case-insensitive), if it starts with it
    /// and has something after it.
    fn strip_prefix(&self, prefix: &str) -> Option<Self> {
        let n = prefix.len();
        let head = self.text.get(..n)?;
        (self.text.len() > n && head.eq_ignore_ascii_case(prefix.as_bytes()))
            .then(|| Token { text: &self.text[n..], start: self.start + n })
    }
}

/// The whitespace tokenizer and recursive-descent (with an explicit stack) parser of
/// the hierarchy and the motion header.
struct Lexer<'a> {
    text: &'a [u8],
    pos: usize,
}

impl<'a> Lexer<'a> {
    fn new(text: &'a [u8]) -> Self {
        let pos = if text.starts_with(BOM) { BOM.len() } else { 0 };
        Lexer { text, pos }
    }

    fn peek(&self) -> Option<Token<'a>> {
        let t = self.text;
        let mut i = self.pos;
        while i < t.len() && is_space(t[i]) {
            i += 1;
        }
        if i >= t.len() {
            return None;
        }
        let start = i;
        if is_brace(t[i]) {
            i += 1;
        } else {
            while i < t.len() && !is_space(t[i]) && !is_brace(t[i]) {
                i += 1;
            }
        }
        Some(Token { text: &t[start..i], start })
    }

    /// A name: from the next non-blank character (on a later line too when
    /// `any_line`, else only on the current line) to the end of its line or the first
    /// brace, without trailing whitespace; `None` (nothing consumed) when that is
    /// empty.
    fn name(&mut self, any_line: bool) -> Option<Token<'a>> {
        let t = self.text;
        let mut i = self.pos;
        while i < t.len() && is_space(t[i]) && (any_line || !is_line_end(t[i])) {
            i += 1;
        }
        let start = i;
        while i < t.len() && !is_line_end(t[i]) && !is_brace(t[i]) {
            i += 1;
        }
        let mut end = i;
        while end > start && is_space(t[end - 1]) {
            end -= 1;
        }
        (end > start).then(|| {
            self.pos = end;
            Token { text: &t[start..end], start }
        })
    }

    /// The next token, or an "unexpected end of file" error naming what was expected.
    fn next_or(&mut self, expected: impl FnOnce() -> String) -> Result<Token<'a>> {
        match self.peek() {
            Some(t) => {
                self.pos = t.start + t.text.len();
                Ok(t)
            }
            None => Err(error_at(
                self.text,
                self.text.len(),
                format!("unexpected end of file: expected {}", expected()),
            )),
        }
    }

    fn error(&self, pos: usize, message: String) -> Error {
        error_at(self.text, pos, message)
    }

    fn unexpected(&self, t: Token, expected: &str) -> Error {
        self.error(t.start, format!("expected {expected}, found `{}`", show(t.text)))
    }

    /// Consumes a token that must be `keyword`.
    fn keyword(&mut self, keyword: &str, expected: impl Fn() -> String) -> Result<()> {
        let t = self.next_or(&expected)?;
        if t.is(keyword) {
            Ok(())
        } else {
            Err(self.unexpected(t, &expected()))
        }
    }

    fn number(&mut self, after: &str) -> Result<f64> {
        let expected = || format!("a number after `{after}`");
        let t = self.next_or(expected)?;
        parse_f64(t.text).ok_or_else(|| self.unexpected(t, &expected()))
    }

    fn vec3(&mut self, after: &str) -> Result<Vec3> {
        Ok([self.number(after)?, self.number(after)?, self.number(after)?])
    }

    /// `HIERARCHY`, the `ROOT` blocks and `MOTION`.
    fn hierarchy(&mut self) -> Result<Vec<RawJoint<'a>>> {
        self.keyword("HIERARCHY", || "`HIERARCHY`".into())?;
        let mut joints: Vec<RawJoint<'a>> = Vec::new();
        // Joints whose block is open, innermost last.
        let mut open: Vec<usize> = Vec::new();
        loop {
            let expected = if joints.is_empty() { "`ROOT`" } else { "`ROOT` or `MOTION`" };
            let t = self.next_or(|| expected.into())?;
            if t.is("MOTION") && !joints.is_empty() {
                return Ok(joints);
            }
            if !t.is("ROOT") {
                return Err(self.unexpected(t, expected));
            }
            self.open_joint(&mut joints, &mut open, None)?;
            while let Some(&top) = open.last() {
                let expected = || {
                    format!(
                        "`}}` closing joint `{}`, or `JOINT` or `End Site`",
                        show(joints[top].name.unwrap_or_default())
                    )
                };
                let t = self.next_or(expected)?;
                if t.is("JOINT") {
                    self.open_joint(&mut joints, &mut open, Some(top))?;
                } else if t.is("End") {
                    self.end_site(&mut joints, top)?;
                } else if t.is("}") {
                    open.pop();
                } else {
                    return Err(self.unexpected(t, &expected()));
                }
            }
        }
    }

    /// After `ROOT` or `JOINT`: the name, `{`, `OFFSET` and `CHANNELS`.
    fn open_joint(
        &mut self,
        joints: &mut Vec<RawJoint<'a>>,
        open: &mut Vec<usize>,
        parent: Option<usize>,
    ) -> Result<()> {
        let keyword = if parent.is_some() { "JOINT" } else { "ROOT" };
        let Some(name_token) = self.name(true) else {
            // Only a brace or the end of the input follows.
            let expected = || format!("a joint name after `{keyword}`");
            let t = self.next_or(expected)?;
            return Err(self.unexpected(t, &expected()));
        };
        let name = show(name_token.text);
        self.keyword("{", || format!("`{{` after `{keyword} {name}`"))?;
        let mut offset = None;
        let mut channels = None;
        loop {
            match self.peek() {
                Some(t) if t.is("OFFSET") => {
                    if offset.is_some() {
                        return Err(
                            self.error(t.start, format!("duplicate `OFFSET` in joint `{name}`"))
                        );
                    }
                    self.pos = t.start + t.text.len();
                    offset = Some(self.vec3("OFFSET")?);
                }
                Some(t) if t.is("CHANNELS") => {
                    if channels.is_some() {
                        return Err(
                            self.error(t.start, format!("duplicate `CHANNELS` in joint `{name}`"))
                        );
                    }
                    self.pos = t.start + t.text.len();
                    channels = Some(self.channels()?);
                }
                _ => break,
            }
        }
        let Some(offset) = offset else {
            let expected = format!("`OFFSET` in joint `{name}`");
            return Err(match self.peek() {
                Some(t) => self.unexpected(t, &expected),
                None => self
                    .error(self.text.len(), format!("unexpected end of file: expected {expected}")),
            });
        };
        joints.push(RawJoint {
            name: Some(name_token.text),
            parent,
            offset,
            channels: channels.unwrap_or_default(),
            is_end_site: false,
        });
        open.push(joints.len() - 1);
        Ok(())
    }

    /// After `CHANNELS`: the count and exactly that many distinct labels.
    fn channels(&mut self) -> Result<Vec<Channel>> {
        let expected = "a channel count from 0 to 6 after `CHANNELS`";
        let t = self.next_or(|| expected.into())?;
        let n = std::str::from_utf8(t.text)
            .ok()
            .and_then(|s| s.parse::<usize>().ok())
            .filter(|&n| n <= 6)
            .ok_or_else(|| self.unexpected(t, expected))?;
        let mut channels: Vec<Channel> = Vec::with_capacity(n);
        for i in 1..=n {
            let expected = || {
                format!(
                    "channel label {i} of {n} after `CHANNELS {n}` \
                     (Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)"
                )
            };
            let t = self.next_or(expected)?;
            let c = channel_from_bytes(t.text).ok_or_else(|| self.unexpected(t, &expected()))?;
            if channels.contains(&c) {
                return Err(self.error(
                    t.start,
                    format!("duplicate channel `{}` after `CHANNELS {n}`", c.label()),
                ));
            }
            channels.push(c);
        }
        if let Some(t) = self.peek().filter(|t| channel_from_bytes(t.text).is_some()) {
            return Err(self.error(
                t.start,
                format!(
                    "`CHANNELS {n}` declares {n} channels but another channel label follows: `{}`",
                    show(t.text)
                ),
            ));
        }
        Ok(channels)
    }

    /// After `End`: `Site`, an optional name on the same line, `{ OFFSET x y z }`.
    fn end_site(&mut self, joints: &mut Vec<RawJoint<'a>>, parent: usize) -> Result<()> {
        self.keyword("Site", || "`Site` after `End`".into())?;
        let name = self.name(false).map(|t| t.text);
        self.keyword("{", || "`{` after `End Site`".into())?;
        self.keyword("OFFSET", || "`OFFSET` in `End Site`".into())?;
        let offset = self.vec3("OFFSET")?;
        self.keyword("}", || "`}` closing `End Site`".into())?;
        joints.push(RawJoint {
            name,
            parent: Some(parent),
            offset,
            channels: Vec::new(),
            is_end_site: true,
        });
        Ok(())
    }

    /// `Frames: N` or `Frames:N`; returns N and the position of the number.
    fn frame_count(&mut self) -> Result<(usize, usize)> {
        let t = self.next_or(|| "`Frames:`".into())?;
        let n = if t.is("Frames:") {
            self.next_or(|| "a frame count after `Frames:`".into())?
        } else {
            t.strip_prefix("Frames:").ok_or_else(|| self.unexpected(t, "`Frames:`"))?
        };
        match std::str::from_utf8(n.text).ok().and_then(|s| s.parse::<usize>().ok()) {
            Some(count) => Ok((count, n.start)),
            None if n.text.iter().all(u8::is_ascii_digit) => {
                Err(self.error(n.start, format!("frame count `{}` is too large", show(n.text))))
            }
            None => Err(self.unexpected(n, "a non-negative integer frame count after `Frames:`")),
        }
    }

    /// `Frame Time: t` or `Frame Time:t`.
    fn frame_time(&mut self) -> Result<f64> {
        self.keyword("Frame", || "`Frame Time:`".into())?;
        let t = self.next_or(|| "`Time:` after `Frame`".into())?;
        let v = if t.is("Time:") {
            self.next_or(|| "a number after `Frame Time:`".into())?
        } else {
            t.strip_prefix("Time:").ok_or_else(|| self.unexpected(t, "`Time:` after `Frame`"))?
        };
        parse_f64(v.text)
            .filter(|&x| x >= 0.0)
            .ok_or_else(|| self.unexpected(v, "a finite non-negative number after `Frame Time:`"))
    }
}

/// Reads the frame rows from byte `start` on: each non-blank line is one row of `nch`
/// numbers. Returns the frame count and the values.
///
/// Well-formed rows take [`fast_rows`] (over pieces of the section in parallel when
/// it is large); on anything else [`checked_rows`] reads the section again for the
/// error (or, with a frame-count mismatch accepted, for the rows).
fn read_rows(
    text: &[u8],
    start: usize,
    nch: usize,
    declared: usize,
    count_at: usize,
    opts: &ReadOptions,
) -> Result<(usize, Vec<f64>)> {
    if nch > 0 {
        if let Some(read) = fast_section(&text[start..], nch, declared, opts) {
            return Ok(read);
        }
    }
    checked_rows(text, start, nch, declared, count_at, opts)
}

/// Frame sections at least this long are read in parallel pieces.
const PAR_SECTION_BYTES: usize = 512 << 10;
/// The bytes of one parallel piece of a frame section (about; it ends at a line end).
const SECTION_PIECE_BYTES: usize = 256 << 10;

/// The frame rows of a `section` (after the frame time) of well-formed rows: the row
/// count and the values, or `None` when some row is not `nch` finite numbers, or the
/// row count differs from `declared` (and that is not accepted).
fn fast_section(
    section: &[u8],
    nch: usize,
    declared: usize,
    opts: &ReadOptions,
) -> Option<(usize, Vec<f64>)> {
    // Every value takes at least two bytes (digit and separator), except the last.
    let most = section.len() / 2 + 1;
    if section.len() < PAR_SECTION_BYTES || rayon::current_num_threads() < 2 {
        let n = declared.checked_mul(nch).filter(|&n| n <= most)?;
        let mut values = vec![0.0; n];
        return (fast_rows(section, nch, &mut values)? == declared).then_some((declared, values));
    }
    let pieces = line_pieces(section, SECTION_PIECE_BYTES);
    let counts = crate::batch::in_parallel(pieces.iter(), |&(a, b)| count_rows(&section[a..b]));
    let rows: usize = counts.iter().sum();
    if rows != declared && !opts.accept_frame_count_mismatch {
        return None;
    }
    let mut values = vec![0.0; rows.checked_mul(nch).filter(|&n| n <= most)?];
    let mut rest = values.as_mut_slice();
    let mut work = Vec::with_capacity(pieces.len());
    for (&(a, b), &c) in pieces.iter().zip(&counts) {
        let (out, tail) = std::mem::take(&mut rest).split_at_mut(c * nch);
        work.push((&section[a..b], out));
        rest = tail;
    }
    let read =
        crate::batch::in_parallel(work.into_iter(), |(piece, out)| fast_rows(piece, nch, out));
    read.iter().all(Option::is_some).then_some((rows, values))
}

/// `text` cut into consecutive byte ranges of about `size` bytes, each ending just
/// after a line end (`\n`, `\r\n` or `\r`; the last at the end of `text`).
fn line_pieces(text: &[u8], size: usize) -> Vec<(usize, usize)> {
    let mut pieces = Vec::with_capacity(text.len() / size + 1);
    let mut a = 0;
    while a < text.len() {
        let target = a + size;
        let b = match text.get(target..).and_then(|t| memchr::memchr2(b'\n', b'\r', t)) {
            Some(i) => {
                let e = target + i;
                if text[e] == b'\r' && text.get(e + 1) == Some(&b'\n') {
                    e + 2
                } else {
                    e + 1
                }
            }
            None => text.len(),
        };
        pieces.push((a, b));
        a = b;
    }
    pieces
}

/// The number of non-blank lines of `text` (lines that hold something other than
/// spaces, tabs, vertical tabs and form feeds).
fn count_rows(text: &[u8]) -> usize {
    let mut rows = 0;
    let mut pos = 0;
    loop {
        let end = memchr::memchr2(b'\n', b'\r', &text[pos..]).map_or(text.len(), |i| pos + i);
        rows += usize::from(text[pos..end].iter().any(|&b| !is_blank(b)));
        if end == text.len() {
            return rows;
        }
        pos = end + 1;
    }
}

/// Spaces and tabs: what separates the numbers of a frame row.
#[inline(always)]
fn is_blank(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | 0x0b | 0x0c)
}

/// Reads the rows of whole lines `text` into `out`, `nch` finite numbers per non-blank
/// line; the row count if they fill `out` exactly, else `None` (a token that is not a
/// finite number as [`parse_f64`] reads it, a row of more or fewer numbers, more or
/// fewer rows than `out` holds).
fn fast_rows(text: &[u8], nch: usize, out: &mut [f64]) -> Option<usize> {
    let n = text.len();
    let mut pos = 0;
    let mut rows = out.chunks_exact_mut(nch);
    let mut count = 0;
    loop {
        while pos < n && is_space(text[pos]) {
            pos += 1;
        }
        if pos == n {
            return rows.next().is_none().then_some(count);
        }
        let row = rows.next()?;
        for (k, slot) in row.iter_mut().enumerate() {
            if k > 0 {
                // The previous number ended at a blank or a line end.
                while pos < n && is_blank(text[pos]) {
                    pos += 1;
                }
            }
            let (v, used) = fast_float2::parse_partial::<f64, _>(&text[pos..]).ok()?;
            pos += used;
            // The token ends with the number and the number is finite.
            if (pos < n && !is_space(text[pos])) || !v.is_finite() {
                return None;
            }
            *slot = v;
        }
        while pos < n && is_blank(text[pos]) {
            pos += 1;
        }
        if pos < n && !is_line_end(text[pos]) {
            return None;
        }
        count += 1;
    }
}

/// The reader of [`read_rows`] that checks every token and names the first problem.
fn checked_rows(
    text: &[u8],
    start: usize,
    nch: usize,
    declared: usize,
    count_at: usize,
    opts: &ReadOptions,
) -> Result<(usize, Vec<f64>)> {
    let n = text.len();
    // Every value takes at least two bytes (digit and separator), except the last.
    let capacity = declared.saturating_mul(nch).min((n - start) / 2 + 1);
    let mut values = Vec::with_capacity(capacity);
    let declared_line = || locate(text, count_at).0;
    let mut rows = 0usize;
    let mut pos = start;
    loop {
        // One line.
        let mut count = 0usize;
        let mut value_end = pos;
        loop {
            while pos < n && matches!(text[pos], b' ' | b'\t' | 0x0b | 0x0c) {
                pos += 1;
            }
            if pos >= n || text[pos] == b'\n' || text[pos] == b'\r' {
                break;
            }
            let token_start = pos;
            while pos < n && !is_space(text[pos]) {
                pos += 1;
            }
            let token = &text[token_start..pos];
            if count == 0 {
                if nch == 0 {
                    return Err(error_at(
                        text,
                        token_start,
                        format!(
                            "unexpected `{}`: the hierarchy has no channels, so there are no motion values",
                            show(token)
                        ),
                    ));
                }
                if rows == declared && !opts.accept_frame_count_mismatch {
                    return Err(error_at(
                        text,
                        token_start,
                        format!(
                            "unexpected frame row {}: `Frames:` on line {} declares {declared} frames",
                            rows + 1,
                            declared_line()
                        ),
                    ));
                }
            }
            if count == nch {
                return Err(error_at(
                    text,
                    token_start,
                    format!(
                        "frame row {} has more than {nch} values (one per channel): found `{}`",
                        rows + 1,
                        show(token)
                    ),
                ));
            }
            let v = parse_f64(token).ok_or_else(|| {
                error_at(
                    text,
                    token_start,
                    format!("expected a number in frame row {}, found `{}`", rows + 1, show(token)),
                )
            })?;
            values.push(v);
            count += 1;
            value_end = pos;
        }
        if count > 0 {
            if count < nch {
                return Err(error_at(
                    text,
                    value_end,
                    format!(
                        "frame row {} has {count} values, expected {nch} (one per channel)",
                        rows + 1
                    ),
                ));
            }
            rows += 1;
        }
        if pos >= n {
            break;
        }
        // Line end: `\n`, `\r\n` or `\r`.
        if text[pos] == b'\r' && pos + 1 < n && text[pos + 1] == b'\n' {
            pos += 1;
        }
        pos += 1;
    }
    if nch == 0 {
        return Ok((declared, values));
    }
    if rows != declared && !opts.accept_frame_count_mismatch {
        return Err(error_at(
            text,
            count_at,
            format!("`Frames:` declares {declared} frames but {rows} frame rows follow"),
        ));
    }
    Ok((rows, values))
}

// ---------------------------------------------------------------------------------
// Writer
// ---------------------------------------------------------------------------------

/// Writes `bvh` as BVH text: tab indentation, `HIERARCHY`, `ROOT` / `JOINT` / `End Site`
/// blocks with `OFFSET` and `CHANNELS` (omitted for joints without channels),
/// `MOTION`, `Frames:`, `Frame Time:` and one line per frame, `\n` line ends. An end
/// site is written as a plain `End Site` when the reader regenerates its name, else
/// as `End Site <name>`. The names are characters here; [`write_bytes`] gives the
/// file's bytes in the [`Bvh::name_encoding`].
///
/// With the default options `parse(write(&bvh, ..).as_bytes())` is identical to `bvh`
/// (floats bit for bit) whenever [`Bvh::validate`] passes and the names are UTF-8.
/// Otherwise the writer still does not panic: a joint is written as an `End Site`
/// only if it is flagged as one, has a parent, no channels and no children (else as a
/// `JOINT`, or `ROOT` without parent); a joint whose parent does not come before it
/// is written as a root; joints are written in depth-first pre-order with the motion
/// columns following them; rows for which `motion` lacks values are left out. Nesting
/// deeper than 64 levels is written with 64 tabs of indentation.
///
/// Numbers: with [`WriteOptions::decimals`] `None`, the shortest text that reads back
/// to the same bits (digits from the `zmij` formatter), in plain decimal form for zero
/// and `1e-5 <= |v| < 1e16` (`-0`, `12`, `0.00001`, `-3.25`) and in exponent form
/// otherwise (`1e-7`, `-2.5e-300`, `1.5e16`): the layout of Rust's `Display` and
/// `LowerExp` (where two shortest texts are equally near the value the last digit may
/// be the other one). With `Some(d)`, `d` digits after the point as
/// `format!("{v:.d$}")` writes them. Large motions are written in pieces of rows in
/// parallel; the text does not depend on it.
#[must_use]
pub fn write<M: AsRef<[f64]>>(bvh: &Bvh<M>, opts: &WriteOptions) -> String {
    let (mut out, pieces) = write_parts(bvh, opts);
    out.reserve(pieces.iter().map(Vec::len).sum());
    for piece in pieces {
        out.push_str(std::str::from_utf8(&piece).expect("the rows are ASCII"));
    }
    out
}

/// The text of [`write()`] in parts: the hierarchy and the motion header, then the
/// frame rows (ASCII) in pieces, written in parallel when there are several.
/// Concatenated in order they are the text.
fn write_parts<M: AsRef<[f64]>>(bvh: &Bvh<M>, opts: &WriteOptions) -> (String, Vec<Vec<u8>>) {
    let nj = bvh.joints.len();
    let parent_of = |j: usize| bvh.joints[j].parent.filter(|&p| p < j);
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nj];
    let mut roots = Vec::new();
    for j in 0..nj {
        match parent_of(j) {
            Some(p) => children[p].push(j),
            None => roots.push(j),
        }
    }
    // The written order (depth-first pre-order) with each joint's depth.
    let mut order: Vec<(usize, usize)> = Vec::with_capacity(nj);
    let mut pending: Vec<(usize, usize)> = roots.iter().rev().map(|&r| (r, 0)).collect();
    while let Some((j, depth)) = pending.pop() {
        order.push((j, depth));
        pending.extend(children[j].iter().rev().map(|&c| (c, depth + 1)));
    }
    let as_end_site: Vec<bool> = (0..nj)
        .map(|j| {
            let joint = &bvh.joints[j];
            joint.is_end_site
                && parent_of(j).is_some()
                && joint.channels.is_empty()
                && children[j].is_empty()
        })
        .collect();
    let written: Vec<usize> = order.iter().map(|&(j, _)| j).collect();
    let plain = plain_end_sites(bvh, &written, &as_end_site);

    // The frame rows present (whole rows, at most `frames`).
    let nch = bvh.num_channels();
    let motion = bvh.motion.as_ref();
    let rows = motion.len().checked_div(nch).map(|full| &motion[..bvh.frames.min(full) * nch]);
    let mut out = String::with_capacity(64 * nj + 64);
    out.push_str("HIERARCHY\n");
    let indent = |out: &mut String, depth: usize| {
        out.extend(std::iter::repeat_n('\t', depth.min(MAX_INDENT)))
    };
    // Depths of the blocks still open, innermost last.
    let mut open: Vec<usize> = Vec::new();
    let close_to = |out: &mut String, open: &mut Vec<usize>, depth: usize| {
        while open.last().is_some_and(|&d| d >= depth) {
            let d = open.pop().unwrap_or_default();
            indent(out, d);
            out.push_str("}\n");
        }
    };
    for &(j, depth) in &order {
        close_to(&mut out, &mut open, depth);
        let joint = &bvh.joints[j];
        indent(&mut out, depth);
        if plain[j] {
            out.push_str("End Site\n");
        } else if as_end_site[j] {
            out.push_str("End Site ");
            out.push_str(&joint.name);
            out.push('\n');
        } else {
            out.push_str(if depth == 0 { "ROOT " } else { "JOINT " });
            out.push_str(&joint.name);
            out.push('\n');
        }
        indent(&mut out, depth);
        out.push_str("{\n");
        indent(&mut out, depth + 1);
        out.push_str("OFFSET");
        for &v in &joint.offset {
            out.push(' ');
            out.push_str(&number(v, opts.decimals));
        }
        out.push('\n');
        if !joint.channels.is_empty() {
            indent(&mut out, depth + 1);
            let _ = write!(out, "CHANNELS {}", joint.channels.len());
            for c in &joint.channels {
                out.push(' ');
                out.push_str(c.label());
            }
            out.push('\n');
        }
        open.push(depth);
    }
    close_to(&mut out, &mut open, 0);

    out.push_str("MOTION\n");
    let _ = writeln!(out, "Frames: {}", bvh.frames);
    out.push_str("Frame Time: ");
    out.push_str(&number(bvh.frame_time, None));
    out.push('\n');

    let mut pieces = Vec::new();
    if let Some(rows) = rows {
        let offsets = bvh.channel_offsets();
        let columns: Vec<usize> = written
            .iter()
            .flat_map(|&j| offsets[j]..offsets[j] + bvh.joints[j].channels.len())
            .collect();
        let write_piece = |piece: &[f64]| {
            let mut s = Vec::with_capacity(12 * piece.len());
            push_rows(&mut s, piece, nch, &columns, opts.decimals);
            s
        };
        pieces = if rows.len() < 2 * WRITE_PIECE_VALUES {
            vec![write_piece(rows)]
        } else {
            let per = WRITE_PIECE_VALUES.div_ceil(nch) * nch;
            crate::batch::in_parallel(rows.chunks(per), write_piece)
        };
    }
    (out, pieces)
}

/// Frame rows with at least twice this many values are written in parallel pieces of
/// about this many values.
const WRITE_PIECE_VALUES: usize = 1 << 16;

/// Appends the frame rows `rows` (`nch` values each), each row's values in the order
/// `columns`, one line per row.
fn push_rows(
    out: &mut Vec<u8>,
    rows: &[f64],
    nch: usize,
    columns: &[usize],
    decimals: Option<usize>,
) {
    for row in rows.chunks_exact(nch) {
        for (k, &c) in columns.iter().enumerate() {
            if k > 0 {
                out.push(b' ');
            }
            push_number(out, row[c], decimals);
        }
        out.push(b'\n');
    }
}

/// The file [`write()`] describes, as bytes: the names encoded in
/// [`Bvh::written_name_encoding`] (UTF-8, or Latin-1 byte for byte), everything else
/// is ASCII. `parse(&write_bytes(&bvh, &WriteOptions::default()))` is identical to
/// `bvh`, names and [`Bvh::name_encoding`] included, whenever [`Bvh::validate`] passes.
#[must_use]
pub fn write_bytes<M: AsRef<[f64]>>(bvh: &Bvh<M>, opts: &WriteOptions) -> Vec<u8> {
    write_bytes_parts(bvh, opts).into_vec()
}

/// The bytes of [`write_bytes`] in parts, to be copied where they go without being
/// joined first ([`BvhBytes::copy_to`]).
#[must_use]
pub fn write_bytes_parts<M: AsRef<[f64]>>(bvh: &Bvh<M>, opts: &WriteOptions) -> BvhBytes {
    let (head, rows) = write_parts(bvh, opts);
    // Only the names can be outside ASCII, and they are in the head.
    let head = match bvh.written_name_encoding() {
        NameEncoding::Latin1 if !head.is_ascii() => latin1_bytes(&head),
        _ => head.into_bytes(),
    };
    BvhBytes { parts: std::iter::once(head).chain(rows).collect() }
}

/// The bytes of a BVH file in consecutive parts ([`write_bytes_parts`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BvhBytes {
    parts: Vec<Vec<u8>>,
}

impl BvhBytes {
    /// The number of bytes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.parts.iter().map(Vec::len).sum()
    }

    /// Whether there are no bytes (never: a file has a header).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The bytes in one buffer (the one part itself, when there is one).
    #[must_use]
    pub fn into_vec(mut self) -> Vec<u8> {
        if self.parts.len() == 1 {
            return self.parts.pop().unwrap_or_default();
        }
        let mut out = vec![0; self.len()];
        self.copy_to(&mut out);
        out
    }

    /// Copies the bytes into `out`, the parts in parallel when there are several.
    ///
    /// # Panics
    /// If `out.len() != self.len()`.
    pub fn copy_to(&self, out: &mut [u8]) {
        assert_eq!(out.len(), self.len(), "BvhBytes::copy_to: wrong output length");
        let mut rest = out;
        let mut pairs = Vec::with_capacity(self.parts.len());
        for p in &self.parts {
            let (dst, tail) = rest.split_at_mut(p.len());
            pairs.push((dst, p.as_slice()));
            rest = tail;
        }
        if let [(dst, src)] = pairs.as_mut_slice() {
            dst.copy_from_slice(src);
        } else {
            crate::batch::in_parallel(pairs.into_iter(), |(dst, src)| dst.copy_from_slice(src));
        }
    }
}

/// Appends `v` with `decimals` digits after the point (as `format!("{v:.d$}")`), or
/// (for `None`) as the shortest text that parses back to the same bits: for
/// `1e-5 <= |v| < 1e16` and zero in plain decimal form (`format!("{v}")`: `-0`, `12`,
/// `0.00001`, `1234.5678`), else in exponent form (`format!("{v:e}")`: `1e-7`,
/// `-2.5e-300`, `1.5e16`); `NaN`, `inf`, `-inf` for the non-finite. Numbers with at
/// most 8 decimals below `1e7` (most values exporters write) take the exact fast path
/// [`push_short_decimal`]; the others' digits come
/// from the `zmij` shortest round-trip formatter, laid out as Rust's `Display` /
/// `LowerExp` lay them out: the same text, except that where two shortest texts are
/// equally near `v` the last digit may be the other one (both read back as `v`).
#[inline]
fn push_number(out: &mut Vec<u8>, v: f64, decimals: Option<usize>) {
    if let Some(d) = decimals {
        if !push_fixed(out, v, d) {
            out.extend_from_slice(format!("{v:.d$}").as_bytes());
        }
        return;
    }
    if push_short_decimal(out, v) {
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format(v);
    // `zmij` writes `12.0` for `12` and `1e+16` for `1e16`; the rest is as `Display`.
    // (The exponent form, and so a `+` to drop, appears only outside the plain range.)
    let b = s.as_bytes();
    let n = b.len();
    if n > 2 && b[n - 2] == b'.' && b[n - 1] == b'0' {
        out.extend_from_slice(&b[..n - 2]);
    } else if let Some(e) = (v.abs() >= 1e16)
        .then(|| b.iter().position(|&c| c == b'e').filter(|&e| b.get(e + 1) == Some(&b'+')))
        .flatten()
    {
        out.extend_from_slice(&b[..=e]);
        out.extend_from_slice(&b[e + 2..]);
    } else {
        out.extend_from_slice(b);
    }
}

/// The shortest text of `v` (as [`push_number`] writes it for `None`) when
/// `1e-5 <= |v| < 1e7` and some decimal with at most 8 digits after the point reads back
/// as `v` (numbers written by exporters with few decimals, such as `83.5315`); returns
/// `false`, appending nothing, otherwise.
///
/// Why it is the shortest text: `k = round(|v| 1e8)` is found from the product (its
/// error is below 0.25 for `|v| < 1e7`), and `k / 1e8 == |v|` (a correctly rounded
/// division, i.e. exactly what reading the text `k 1e-8` gives) checks that it reads
/// back. Below `1e7` one unit of the last place of `v` is under `2e-9`, so no other
/// multiple of `1e-8` reads back as `v`, and any shorter text would be such a
/// multiple: the shortest text is `k 1e-8` without its trailing zeros. The digits are
/// formed eight at a time in one register (no division instruction, no table, no
/// branch on the digit count) and stored as whole words.
#[inline(always)]
fn push_short_decimal(out: &mut Vec<u8>, v: f64) -> bool {
    let a = v.abs();
    if !(1e-5..1e7).contains(&a) {
        return false;
    }
    // a 1e8 < 1e15: exact in i64, and the conversions are single instructions.
    let k = (a * 1e8 + 0.5) as i64;
    if k as f64 / 1e8 != a {
        return false;
    }
    let k = k as u64;
    let (int, frac) = (ascii_digits8(k / 100_000_000), ascii_digits8(k % 100_000_000));
    // The last digit is in the highest byte: the decimals are those up to the last
    // non-zero one; the integer part starts at its first non-zero digit (or its last).
    let decimals = 8 - ((frac - ASCII_ZEROS).leading_zeros() / 8) as usize;
    let skip = ((int - ASCII_ZEROS).trailing_zeros() / 8).min(7) as usize;
    let int_len = 8 - skip;
    let n = out.len() + usize::from(v.is_sign_negative());
    out.push(b'-');
    out.truncate(n);
    out.extend_from_slice(&(int >> (8 * skip)).to_le_bytes());
    out.truncate(n + int_len);
    out.push(b'.');
    out.extend_from_slice(&frac.to_le_bytes());
    out.truncate(n + int_len + if decimals > 0 { 1 + decimals } else { 0 });
    true
}

/// Eight `b'0'` bytes in a word.
const ASCII_ZEROS: u64 = 0x3030_3030_3030_3030;

/// The eight decimal digits of `x < 10^8` (with leading zeros) as ASCII bytes in one
/// word, the first digit in the lowest byte (the order they are stored in). Each
/// split is a multiply-shift exact in its range: `x / 10^4` into two 32-bit lanes,
/// `y / 100 = (y 10486) >> 20` for `y < 10^4` into four 16-bit lanes, `y / 10 =
/// (y 103) >> 10` for `y < 100` into eight bytes.
#[inline(always)]
fn ascii_digits8(x: u64) -> u64 {
    let fours = (x / 10_000) | ((x % 10_000) << 32);
    let hundreds = ((fours * 10_486) >> 20) & 0x0000_007F_0000_007F;
    let twos = hundreds | ((fours - hundreds * 100) << 16);
    let tens = ((twos * 103) >> 10) & 0x000F_000F_000F_000F;
    (tens | ((twos - tens * 10) << 8)) + ASCII_ZEROS
}

/// The text of [`push_number`].
fn number(v: f64, decimals: Option<usize>) -> String {
    let mut out = Vec::with_capacity(32);
    push_number(&mut out, v, decimals);
    String::from_utf8(out).expect("numbers are ASCII")
}

/// The powers of ten [`push_fixed`] scales by.
const POW10: [u64; FIXED_MAX_DECIMALS + 1] =
    [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000, 100_000_000, 1_000_000_000];

/// `"00"` to `"99"`, for writing two digits at a time.
const DIGIT_PAIRS: [u8; 200] = {
    let mut t = [0u8; 200];
    let mut i = 0;
    while i < 100 {
        t[2 * i] = b'0' + (i / 10) as u8;
        t[2 * i + 1] = b'0' + (i % 10) as u8;
        i += 1;
    }
    t
};

/// `(q / 10^d, q % 10^d)` for `d <= FIXED_MAX_DECIMALS`, each divisor a constant (a
/// multiplication, not a division instruction).
#[inline(always)]
fn split_decimals(q: u64, d: usize) -> (u64, u64) {
    macro_rules! by {
        ($p:literal) => {
            (q / $p, q % $p)
        };
    }
    match d {
        0 => (q, 0),
        1 => by!(10),
        2 => by!(100),
        3 => by!(1_000),
        4 => by!(10_000),
        5 => by!(100_000),
        6 => by!(1_000_000),
        7 => by!(10_000_000),
        8 => by!(100_000_000),
        _ => by!(1_000_000_000),
    }
}

/// The most decimals [`push_fixed`] writes itself.
const FIXED_MAX_DECIMALS: usize = 9;

/// Appends `v` with `d` digits after the point, the text of `format!("{v:.d$}")`:
/// the exact binary value rounded to `d` decimals, ties to even, with a `-` for
/// every negative value and for `-0` (also when the digits are all zero), and no
/// point for `d = 0`. Exact integer arithmetic: `v = m 2^e` times `10^d` is below
/// `2^93` and shifted right by `-e`, rounded by the bits shifted out. Returns
/// `false`, appending nothing, where that does not apply: more than
/// [`FIXED_MAX_DECIMALS`] decimals, NaN, `|v| >= 2^63`, or `|v| 10^d >= 2^64` (the
/// caller formats those with `format!`).
#[inline]
fn push_fixed(out: &mut Vec<u8>, v: f64, d: usize) -> bool {
    const TWO_63: f64 = 9_223_372_036_854_775_808.0;
    if d > FIXED_MAX_DECIMALS || v.is_nan() || v.abs() >= TWO_63 {
        return false;
    }
    let bits = v.to_bits();
    let (biased, fraction) = (((bits >> 52) & 0x7ff) as i32, bits & ((1 << 52) - 1));
    // v = m 2^e exactly (subnormals have the smallest exponent and no hidden bit)
    let (m, e) = if biased == 0 { (fraction, -1074) } else { (fraction | 1 << 52, biased - 1075) };
    let scaled = u128::from(m) * u128::from(POW10[d]);
    let q: u128 = if e >= 0 {
        scaled << e // |v| < 2^63: e <= 10
    } else if e > -128 {
        let shift = e.unsigned_abs();
        let (q, rest) = (scaled >> shift, scaled & ((1u128 << shift) - 1));
        let half = 1u128 << (shift - 1);
        q + u128::from(rest > half || (rest == half && q & 1 == 1))
    } else {
        0 // below 2^93 2^-128: less than half a unit of the last decimal
    };
    let Ok(q) = u64::try_from(q) else {
        return false;
    };
    if bits >> 63 == 1 {
        out.push(b'-');
    }
    // The integer part and the `d` decimals, each written two digits at a time from
    // the last (at most 20 and 9 digits, and the point).
    let (mut int, mut frac) = split_decimals(q, d);
    let mut buf = [0u8; 32];
    let mut at = buf.len();
    let pair = |buf: &mut [u8; 32], at: &mut usize, x: u64| {
        let x = 2 * x as usize;
        *at -= 2;
        buf[*at..*at + 2].copy_from_slice(&DIGIT_PAIRS[x..x + 2]);
    };
    for _ in 0..d / 2 {
        pair(&mut buf, &mut at, frac % 100);
        frac /= 100;
    }
    if d % 2 == 1 {
        at -= 1;
        buf[at] = b'0' + frac as u8;
    }
    if d > 0 {
        at -= 1;
        buf[at] = b'.';
    }
    while int >= 100 {
        pair(&mut buf, &mut at, int % 100);
        int /= 100;
    }
    if int >= 10 {
        pair(&mut buf, &mut at, int);
    } else {
        at -= 1;
        buf[at] = b'0' + int as u8;
    }
    out.extend_from_slice(&buf[at..]);
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn locate_counts_lines_and_characters() {
        let t = b"ab\ncd\r\nef\rgh\xC3\xA9ij";
        assert_eq!(locate(t, 0), (1, 1));
        assert_eq!(locate(t, 1), (1, 2));
        assert_eq!(locate(t, 3), (2, 1));
        assert_eq!(locate(t, 7), (3, 1));
        assert_eq!(locate(t, 10), (4, 1));
        // After the two-byte `é`: column 4, not 5.
        assert_eq!(locate(t, 14), (4, 4));
        assert_eq!(locate(t, 100), (4, 6));
        assert_eq!(locate(b"\xEF\xBB\xBFab", 4), (1, 2));
        assert_eq!(locate(b"", 0), (1, 1));
    }

    #[test]
    fn ascii_digits8_is_zero_padded_decimal() {
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        let cases = (0..100_000u64).chain([9_999, 10_000, 99_999_999, 10_000_000, 9_999_999]);
        for k in cases.chain((0..100_000).map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x % 100_000_000
        })) {
            assert_eq!(ascii_digits8(k).to_le_bytes(), *format!("{k:08}").as_bytes(), "{k}");
        }
    }

    #[test]
    fn short_decimals_are_written_as_display_writes_them() {
        for v in [
            83.5315,
            -0.0467603,
            1e-5,
            -1e-5,
            0.1,
            12.0,
            -3.0,
            9_999_999.999_999_99,
            0.000_012_34,
            1_234_567.5,
            0.5,
            1.0,
        ] {
            let mut out = Vec::new();
            assert!(push_short_decimal(&mut out, v), "{v}");
            assert_eq!(String::from_utf8(out).unwrap(), format!("{v}"));
        }
        // Outside the range, or no text with 8 decimals reads back: nothing written.
        for v in [
            0.0,
            -0.0,
            1e7,
            9.99e-6,
            0.1 + 0.2,
            1.0 / 3.0,
            f64::NAN,
            f64::INFINITY,
            1e-5f64.next_down(),
            1e-5f64.next_up(),
        ] {
            let mut out = vec![b'x'];
            assert!(!push_short_decimal(&mut out, v), "{v}");
            assert_eq!(out, b"x");
        }
    }

    #[test]
    fn numbers_round_trip_exactly() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -7.0,
            0.1,
            1.0 / 3.0,
            1e-7,
            -2.5e-300,
            5e-324,
            1e16,
            1.7976931348623157e308,
            123456.789,
        ] {
            let s = number(v, None);
            let back = parse_f64(s.as_bytes()).unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v} -> {s}");
            assert!(s.len() < 30, "{s}");
            assert_eq!(s, std_format(v));
        }
        for (v, text) in [(1e16, "1e16"), (-1.5e300, "-1.5e300"), (2.5e-7, "2.5e-7"), (12.0, "12")]
        {
            let s = number(v, None);
            assert_eq!(s, text);
        }
        assert_eq!(number(-0.0, None), "-0");
        assert_eq!(number(2.0, Some(3)), "2.000");
    }

    /// `push_number` with decimals against `format!` (the reference it documents).
    fn check_fixed(v: f64, d: usize) -> std::result::Result<(), TestCaseError> {
        let s = number(v, Some(d));
        prop_assert_eq!(
            &s,
            &format!("{v:.d$}"),
            "{:e} ({:#x}) with {} decimals",
            v,
            v.to_bits(),
            d
        );
        Ok(())
    }

    #[test]
    fn fixed_decimals_are_formats_hard_cases() {
        let ties = [0.5, 1.5, 2.5, -2.5, 0.125, 0.375, -0.0625, 1.0 / 1024.0, 2.0f64.powi(-20)];
        let mut values = vec![0.0, -0.0, 1e-300, -1e-300, 5e-324, -5e-324, 1.0, -1.0, 0.1, 0.7];
        values.extend(ties);
        values.extend([123.456, -9.999_999_95, 0.999_999_999_5, 99.995, 1e15, -4.5e18]);
        values.extend([2.0f64.powi(63) - 1024.0, 9.3e18, 1e300, f64::NAN, f64::INFINITY]);
        values.extend([f64::NEG_INFINITY, f64::MAX, f64::MIN_POSITIVE, -f64::MIN_POSITIVE]);
        for &v in &values {
            for d in 0..=12 {
                for w in
                    [v, f64::from_bits(v.to_bits() + 1), f64::from_bits(v.to_bits().max(1) - 1)]
                {
                    check_fixed(w, d).unwrap();
                }
            }
        }
        // the doubles nearest to halfway between neighbouring decimals
        for d in 0..=9 {
            for k in -2000i64..2000 {
                let v = (k as f64 + 0.5) / 10f64.powi(d as i32);
                for w in [v, f64::from_bits(v.to_bits() + 1), f64::from_bits(v.to_bits() - 1)] {
                    check_fixed(w, d).unwrap();
                }
            }
        }
    }

    proptest! {
        #[test]
        fn fixed_decimals_are_formats(bits in any::<u64>(), d in 0usize..12, scale in -40i32..25) {
            // any double, and doubles of the magnitudes motion files hold
            check_fixed(f64::from_bits(bits), d)?;
            let v = f64::from_bits(bits >> 12 | 0x3ff0_0000_0000_0000) * 2f64.powi(scale);
            check_fixed(if bits & 1 == 1 { -v } else { v }, d)?;
        }
    }

    #[test]
    fn parse_f64_rejects_non_finite() {
        for t in ["nan", "NaN", "inf", "-inf", "infinity", "1e400", "", "1..2", "0x10", "1,5"] {
            assert_eq!(parse_f64(t.as_bytes()), None, "{t}");
        }
        assert_eq!(parse_f64(b"+1E-05"), Some(1e-5));
        assert_eq!(parse_f64(b"-0").map(f64::to_bits), Some((-0.0f64).to_bits()));
        assert_eq!(parse_f64(b".5"), Some(0.5));
    }

    /// What the reader took before `fast-float2`: `str::parse`, finite values only.
    fn std_parse(token: &[u8]) -> Option<f64> {
        let v: f64 = std::str::from_utf8(token).ok()?.parse().ok()?;
        v.is_finite().then_some(v)
    }

    /// The writer's layout before `zmij`: `Display`, or `LowerExp` outside
    /// `1e-5 <= |v| < 1e16`.
    fn std_format(v: f64) -> String {
        if v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
            format!("{v:e}")
        } else {
            format!("{v}")
        }
    }

    /// `s` is `std_format(v)`, or (where two shortest texts are equally near `v`) it
    /// differs from it in one digit only; and it reads back as `v`.
    fn check_written(s: &str, v: f64) -> std::result::Result<(), String> {
        let reference = std_format(v);
        let differ = s.bytes().zip(reference.bytes()).filter(|(a, b)| a != b).count();
        if s.len() != reference.len() || differ > 1 {
            return Err(format!("{s} vs Display {reference}"));
        }
        if v.is_finite() && s.parse::<f64>().map(f64::to_bits) != Ok(v.to_bits()) {
            return Err(format!("{s} does not read back as {v:e}"));
        }
        Ok(())
    }

    fn same(a: Option<f64>, b: Option<f64>) -> bool {
        a.map(f64::to_bits) == b.map(f64::to_bits)
    }

    #[test]
    fn parse_f64_is_str_parse_on_tricky_tokens() {
        let tokens = [
            "0",
            "-0",
            "+0",
            "-0.0",
            "+1",
            "+.5",
            "-.5",
            ".5",
            "5.",
            "5.e3",
            "1e5",
            "1E5",
            "1e+5",
            "1e-5",
            "1e",
            "1e+",
            "1e-",
            "e5",
            ".e5",
            ".",
            "-",
            "+",
            "+-1",
            "--1",
            "1.5.2",
            "1..2",
            "0x10",
            "0X1p3",
            "0b1",
            "1_000",
            "1,5",
            " 1",
            "1 ",
            "1\t",
            "١",
            "inf",
            "+inf",
            "-inf",
            "Infinity",
            "infinity",
            "INF",
            "nan",
            "NaN",
            "-nan",
            "nan(1)",
            "1e400",
            "-1e400",
            "1e-400",
            "2.4703282292062327e-324",
            "2.4703282292062328e-324",
            "4.9406564584124654e-324",
            "2.2250738585072011e-308",
            "2.2250738585072014e-308",
            "1.7976931348623157e308",
            "1.7976931348623158e308",
            "1.7976931348623159e308",
            "9007199254740993",
            "9007199254740992.5",
            "123456789012345678901234567890",
            "0.1000000000000000055511151231257827",
            "0.10000000000000000555111512312578270211815834045410156250000000001",
            "3.141592653589793238462643383279502884197169399375105820974944",
            "00000000000000000000000000001.5",
            "1.00000000000000000000000000000e0",
            "1e99999999999999999999",
            "0e99999999999999999999",
            "1e-99999999999999999999",
            "7.038531e-26",
            "8.98846567431158e307",
            "1.0000000000000002",
            "1.00000000000000011",
            "-12.345678",
            "  ",
            "",
            "1e0x",
            "0.0000001",
            "179.99999999999997",
        ];
        for t in tokens {
            let (a, b) = (parse_f64(t.as_bytes()), std_parse(t.as_bytes()));
            assert!(same(a, b), "{t:?}: {a:?} vs str::parse {b:?}");
        }
        assert_eq!(parse_f64(b"\xff1"), None);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        #[test]
        fn parse_f64_is_str_parse_on_junk(t in "[-+0-9.eE_xXinfa ]{0,24}") {
            let (a, b) = (parse_f64(t.as_bytes()), std_parse(t.as_bytes()));
            prop_assert!(same(a, b), "{:?}: {:?} vs {:?}", t, a, b);
        }

        #[test]
        fn parse_f64_is_str_parse_on_numbers(
            bits in any::<u64>(),
            digits in 0usize..40,
            sign in prop::sample::select(vec!["", "+", "-"]),
            form in 0u8..3,
        ) {
            let v = f64::from_bits(bits).abs();
            prop_assume!(v.is_finite());
            let t = match form {
                0 => format!("{sign}{v:e}"),
                1 => format!("{sign}{v:.digits$e}"),
                _ => format!("{sign}{:.digits$}", v % 1e30),
            };
            let (a, b) = (parse_f64(t.as_bytes()), std_parse(t.as_bytes()));
            prop_assert!(same(a, b), "{:?}: {:?} vs {:?}", t, a, b);
        }

        #[test]
        fn push_number_is_shortest_and_round_trips(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            let s = number(v, None);
            prop_assert!(check_written(&s, v).is_ok(), "{:?}", check_written(&s, v));
        }

        #[test]
        fn short_decimals_take_the_shortest_text(
            k in 0i64..1_000_000_000_000_000, d in 0i32..12, negative in any::<bool>(),
        ) {
            // The double nearest k 10^-d: the fast path must give Display's text exactly
            // (one shortest text is nearest: no tie), and decline only where it says.
            let v = format!("{}{k}e-{d}", if negative { "-" } else { "" }).parse::<f64>().unwrap();
            let mut out = Vec::new();
            let taken = push_short_decimal(&mut out, v);
            if taken {
                prop_assert_eq!(String::from_utf8(out).unwrap(), format!("{v}"));
            } else {
                let a = v.abs();
                let eight = format!("{a:.8}").parse::<f64>().unwrap() == a;
                prop_assert!(!(1e-5..1e7).contains(&a) || !eight, "{v} declined");
            }
            prop_assert!(check_written(&number(v, None), v).is_ok());
        }

        #[test]
        fn push_number_round_trips_near_the_layout_bounds(
            m in 1.0f64..10.0,
            e in prop::sample::select(vec![-7i32, -6, -5, -4, 0, 14, 15, 16, 17, 300, -300, -320]),
        ) {
            for v in [m * 10f64.powi(e), -m * 10f64.powi(e), 10f64.powi(e), 10f64.powi(e).next_down()] {
                let s = number(v, None);
                prop_assert!(check_written(&s, v).is_ok(), "{:?}", check_written(&s, v));
            }
        }

        #[test]
        fn fast_rows_agree_with_checked_rows(
            rows in prop::collection::vec(prop::collection::vec(-1e4f64..1e4, 1..5), 0..12),
            eol in prop::sample::select(vec!["\n", "\r\n", "\r", " \n\n", "\t\r\n \r\n"]),
            junk in prop::option::of((0usize..12, prop::sample::select(vec!["x", "1e", "nan", "1 2", ""]))),
        ) {
            let nch = rows.first().map_or(1, Vec::len);
            let mut text = String::from("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS ");
            text += &format!("{nch}");
            for k in 0..nch {
                text += [" Xposition", " Yposition", " Zposition", " Xrotation"][k];
            }
            text += "\n}\nMOTION\nFrames: ";
            text += &format!("{}\nFrame Time: 0.1{eol}", rows.len());
            for (r, row) in rows.iter().enumerate() {
                let mut cells: Vec<String> = (0..nch).map(|k| row.get(k).map_or(String::from("7"), |v| v.to_string())).collect();
                if let Some((at, j)) = junk {
                    if at == r {
                        cells[0] = j.to_string();
                    }
                }
                text += &cells.join(" \t");
                text += eol;
            }
            let fast = parse(text.as_bytes());
            let start = text.find("0.1").unwrap() + 3;
            let count_at = text.find("Frames: ").unwrap() + 8;
            let checked = checked_rows(text.as_bytes(), start, nch, rows.len(), count_at, &ReadOptions::default());
            match (&fast, &checked) {
                (Ok(b), Ok((f, v))) => {
                    prop_assert_eq!(b.frames, *f);
                    prop_assert_eq!(b.motion.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), v.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
                }
                (Err(a), Err(b)) => prop_assert_eq!(a.to_string(), b.to_string()),
                _ => prop_assert!(false, "{:?} vs {:?}", fast.map(|b| b.frames), checked.map(|c| c.0)),
            }
        }
    }

    #[test]
    fn forward_kinematics_from_channels_is_decode_then_fk() {
        // A root with 6 channels, a ZXY joint, a joint with 2 rotation channels, an
        // end site; frames on both sides of the parallel threshold.
        let head = "HIERARCHY\nROOT a\n{\nOFFSET 1 2 3\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\nJOINT b\n{\nOFFSET 0 1.5 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nJOINT c\n{\nOFFSET 0.5 0 -0.25\nCHANNELS 2 Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\n}\n}\nMOTION\n";
        // Another layout: a root with rotations only, two joints of one order with another
        // between them (a, c), a joint with one rotation and a position channel, one with
        // positions only.
        let other = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Yrotation Xrotation Zrotation\nJOINT b\n{\nOFFSET 0 1 0\nCHANNELS 2 Zposition Xrotation\nJOINT c\n{\nOFFSET 1 0 0\nCHANNELS 3 Yrotation Xrotation Zrotation\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\n}\nJOINT d\n{\nOFFSET 0 0 2\nCHANNELS 2 Yposition Xposition\n}\n}\nMOTION\n";
        let cases = [(head, 11, 1), (head, 11, 7), (head, 11, batch::PAR_THRESHOLD / 4 + 3)];
        let cases =
            cases.into_iter().chain([(other, 10, 9), (other, 10, batch::PAR_THRESHOLD / 4)]);
        for (head, nch, frames) in cases {
            let mut text = format!("{head}Frames: {frames}\nFrame Time: 0.1\n");
            for f in 0..frames {
                let row: Vec<String> = (0..nch)
                    .map(|c| match (f * nch + c) % 97 {
                        5 => "-3e7".to_string(), // beyond the fast sine's range
                        _ => format!("{}", ((f * nch + c) * 7919 % 3600) as f64 / 10.0 - 180.0),
                    })
                    .collect();
                text += &row.join(" ");
                text += "\n";
            }
            let mut b = parse(text.as_bytes()).unwrap();
            for v in b.motion.iter_mut().skip(40).step_by(97) {
                *v = f64::NAN;
            }
            let j = b.joints.len();
            let parents: Vec<i64> =
                b.joints.iter().map(|x| x.parent.map_or(-1, |p| p as i64)).collect();
            let offsets: Vec<f64> = b.joints.iter().flat_map(|x| x.offset).collect();
            let (mut q, mut t) = (vec![0.0; 4 * j * frames], vec![0.0; 3 * j * frames]);
            decode_pose(&b.joints, &b.motion, &mut q, &mut t).unwrap();
            let (mut p1, mut r1) = (vec![0.0; 3 * j * frames], vec![0.0; 4 * j * frames]);
            crate::skeleton::forward_kinematics(&parents, &offsets, &q, Some(&t), &mut p1, &mut r1)
                .unwrap();
            let (mut p2, mut r2) = (vec![f64::NAN; 3 * j * frames], vec![f64::NAN; 4 * j * frames]);
            forward_kinematics(&b.joints, &parents, &b.motion, &mut p2, &mut r2).unwrap();
            // bit for bit, NaN as NaN (the sign of a NaN depends on operand order)
            let bits = |v: &[f64]| {
                v.iter()
                    .map(|x| if x.is_nan() { u64::MAX } else { x.to_bits() })
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&p1), bits(&p2), "{frames} frames");
            assert_eq!(bits(&r1), bits(&r2), "{frames} frames");
        }
        let b =
            parse(format!("{head}Frames: 1\nFrame Time: 0.1\n1 2 3 90 0 0 0 0 0 0 0\n").as_bytes())
                .unwrap();
        let (mut p, mut r) = (vec![0.0; 12], vec![0.0; 16]);
        assert!(matches!(
            forward_kinematics(&b.joints, &[-1, 0, 1], &b.motion, &mut p, &mut r),
            Err(Error::Shape { what: "parents", .. })
        ));
        assert!(forward_kinematics(&b.joints, &[-1, 2, 0, 1], &b.motion, &mut p, &mut r).is_err());
        assert!(matches!(
            forward_kinematics(&b.joints, &[-1, 0, 1, 2], &b.motion[..10], &mut p, &mut r),
            Err(Error::Length { .. })
        ));
        assert!(matches!(
            forward_kinematics(&b.joints, &[-1, 0, 1, 2], &b.motion, &mut p[..9], &mut r),
            Err(Error::OutputLength { .. })
        ));
        forward_kinematics(&b.joints, &[-1, 0, 1, 2], &b.motion, &mut p, &mut r).unwrap();
        // by hand: the root at its position channels (1, 2, 3), turned 90 degrees about
        // z, which takes the offsets (x, y, z) below it to (-y, x, z)
        let want = [1.0, 2.0, 3.0, -0.5, 2.0, 3.0, -0.5, 2.5, 2.75, -0.5, 2.5, 3.75];
        assert!(p.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-15), "{p:?}");
    }

    /// A file of `frames` rows of 3 channels, the rows ending in turn with `\n`,
    /// `\r\n`, `\r` and a blank line; `(text, start of the rows, position of the count)`.
    fn big_file(frames: usize, declared: usize) -> (String, usize, usize) {
        let mut t = String::from(
            "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\n",
        );
        t += &format!("Frames: {declared}\nFrame Time: 0.1");
        let start = t.len();
        let count_at = t.find("Frames: ").unwrap() + 8;
        for f in 0..frames {
            let eol = ["\n", "\r\n", "\r", " \t\n\n"][f % 4];
            t += &format!("{eol}{} -{}.25 {:e}", f as f64 / 7.0, f % 360, (f as f64).sqrt() * 1e-7);
        }
        t += "\r\n";
        (t, start, count_at)
    }

    #[test]
    fn parallel_rows_agree_with_checked_rows() {
        let frames = 40_000; // a frame section of about 1.8 MB: read in pieces
        let (text, start, count_at) = big_file(frames, frames);
        assert!(text.len() - start > 2 * PAR_SECTION_BYTES);
        let opts = ReadOptions::default();
        let (f, v) = checked_rows(text.as_bytes(), start, 3, frames, count_at, &opts).unwrap();
        let b = parse(text.as_bytes()).unwrap();
        assert_eq!((b.frames, f), (frames, frames));
        assert!(b.motion.iter().zip(&v).all(|(a, c)| a.to_bits() == c.to_bits()));
        assert_eq!(b.motion.len(), v.len());
        // A wrong declared count: the same error, or with the mismatch accepted the rows.
        let (text, start, count_at) = big_file(frames, frames + 1);
        let e = parse(text.as_bytes()).unwrap_err().to_string();
        let c = checked_rows(text.as_bytes(), start, 3, frames + 1, count_at, &opts).unwrap_err();
        assert_eq!(e, c.to_string());
        assert!(e.contains("declares 40001 frames but 40000 frame rows follow"), "{e}");
        let lax = ReadOptions { accept_frame_count_mismatch: true };
        let b = parse_with(text.as_bytes(), &lax).unwrap();
        assert_eq!(b.frames, frames);
        assert!(b.motion.iter().zip(&v).all(|(a, c)| a.to_bits() == c.to_bits()));
        // A bad token deep in the section and a short row: the checked reader's error.
        for (from, to) in [(" -100.25 ", " -100.25x "), (" -200.25 ", " ")] {
            let (text, start, count_at) = big_file(frames, frames);
            let at = text.rfind(from).unwrap();
            let bad = format!("{}{to}{}", &text[..at], &text[at + from.len()..]);
            let e = parse(bad.as_bytes()).unwrap_err().to_string();
            let c = checked_rows(bad.as_bytes(), start, 3, frames, count_at, &opts).unwrap_err();
            assert_eq!(e, c.to_string());
            assert!(e.contains("frame row"), "{e}");
        }
    }

    #[test]
    fn parallel_writing_round_trips() {
        // 3 x 50,000 values: written in parallel pieces.
        let frames = 50_000;
        let (text, _, _) = big_file(frames, frames);
        let b = parse(text.as_bytes()).unwrap();
        assert!(b.motion.len() >= 2 * WRITE_PIECE_VALUES);
        let out = write(&b, &WriteOptions::default());
        let back = parse(out.as_bytes()).unwrap();
        assert_eq!(back.frames, frames);
        assert!(back.motion.iter().zip(&b.motion).all(|(a, c)| a.to_bits() == c.to_bits()));
        // Row k is the k-th line after the frame time, each number as `Display` writes it.
        let rows: Vec<&str> =
            out.lines().skip_while(|l| !l.starts_with("Frame Time")).skip(1).collect();
        assert_eq!(rows.len(), frames);
        for k in [0, 1, 21_845, 21_846, 43_690, frames - 1] {
            let want: Vec<String> =
                b.motion[3 * k..3 * k + 3].iter().map(|&v| std_format(v)).collect();
            assert_eq!(rows[k], want.join(" "), "row {k}");
        }
        let six = write(&b, &WriteOptions { decimals: Some(6) });
        assert_eq!(six.lines().last().unwrap(), {
            let v = &b.motion[3 * (frames - 1)..];
            format!("{:.6} {:.6} {:.6}", v[0], v[1], v[2])
        });
    }

    #[test]
    fn line_pieces_end_at_line_ends() {
        let text = b"1 2\r\n3 4\r5 6\n\n7 8\r\n";
        for size in 1..text.len() + 2 {
            let pieces = line_pieces(text, size);
            assert_eq!(pieces.first().map(|p| p.0), Some(0));
            assert_eq!(pieces.last().map(|p| p.1), Some(text.len()));
            for w in pieces.windows(2) {
                assert_eq!(w[0].1, w[1].0);
                let end = &text[..w[0].1];
                assert!(end.ends_with(b"\n") || (end.ends_with(b"\r") && text[w[0].1] != b'\n'));
            }
            let rows: usize = pieces.iter().map(|&(a, b)| count_rows(&text[a..b])).sum();
            assert_eq!(rows, 4, "{size}");
        }
    }

    #[test]
    fn channel_labels() {
        for c in Channel::ALL {
            assert_eq!(Channel::from_label(c.label()), Some(c));
            assert_eq!(Channel::from_label(&c.label().to_uppercase()), Some(c));
        }
        assert_eq!(Channel::from_label("zPoSiTiOn"), Some(Channel::Zposition));
        assert_eq!(Channel::from_label("yROTATION"), Some(Channel::Yrotation));
        for bad in [
            "Wrotation",
            "Xrot",
            "",
            "X",
            "rotation",
            "Xrotationx",
            "XXrotation",
            "Xpositio",
            "1position",
        ] {
            assert_eq!(Channel::from_label(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn lexer_splits_braces() {
        let mut l = Lexer::new(b"  ROOT Hips{}}\r\n x");
        let mut toks = Vec::new();
        while let Some(t) = l.peek() {
            l.pos = t.start + t.text.len();
            toks.push(String::from_utf8_lossy(t.text).into_owned());
        }
        assert_eq!(toks, ["ROOT", "Hips", "{", "}", "}", "x"]);
    }
}
