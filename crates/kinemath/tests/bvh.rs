//! Integration tests of the BVH reader and writer: the sample clips in `python/kinemath/data/bvh/`,
//! hand-made edge cases, malformed input (with the reported positions), truncation,
//! random bytes and mutations, local-pose decoding and a round-trip property test.
//! The files and tables of `tests/data/bvh_fixtures/` are shared with the Python tests.

use std::time::{Duration, Instant};

use kinemath::bvh::{self, Bvh, Channel, Joint, NameEncoding, ReadOptions, WriteOptions};
use kinemath::euler::{self, EulerSeq};
use kinemath::Error;
use proptest::prelude::*;

mod support;
use support::{close, XorShift};

// ---------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------

fn data(name: &str) -> Vec<u8> {
    let path = format!("{}/../../python/kinemath/data/bvh/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A file of `tests/data/bvh_fixtures/`, shared with the Python tests.
fn fixture(name: &str) -> String {
    let path = format!("{}/../../tests/data/bvh_fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The `about` and the table of a JSON file of `tests/data/bvh_fixtures/`.
fn fixture_json(name: &str) -> serde_json::Value {
    serde_json::from_str(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Equality with floats compared bit for bit.
fn assert_identical(a: &Bvh, b: &Bvh) {
    assert_eq!(a.joints.len(), b.joints.len(), "joint count");
    for (i, (x, y)) in a.joints.iter().zip(&b.joints).enumerate() {
        assert_eq!(x.name, y.name, "joint {i} name");
        assert_eq!(x.parent, y.parent, "joint {i} parent");
        assert_eq!(bits(&x.offset), bits(&y.offset), "joint {i} offset");
        assert_eq!(x.channels, y.channels, "joint {i} channels");
        assert_eq!(x.is_end_site, y.is_end_site, "joint {i} end site");
    }
    assert_eq!(a.name_encoding, b.name_encoding, "name encoding");
    assert_eq!(a.frame_time.to_bits(), b.frame_time.to_bits(), "frame time");
    assert_eq!(a.frames, b.frames, "frames");
    assert_eq!(a.motion.len(), b.motion.len(), "motion length");
    if let Some(k) = (0..a.motion.len()).find(|&k| a.motion[k].to_bits() != b.motion[k].to_bits()) {
        panic!("motion value {k}: {} != {}", a.motion[k], b.motion[k]);
    }
}

fn round_trip(b: &Bvh) -> Bvh {
    let bytes = bvh::write_bytes(b, &WriteOptions::default());
    bvh::parse(&bytes)
        .unwrap_or_else(|e| panic!("re-parse failed: {e}\n{}", String::from_utf8_lossy(&bytes)))
}

fn ok(text: &str) -> Bvh {
    bvh::parse(text.as_bytes()).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The line, column and message of the error `text` must produce.
fn err(text: &str) -> (usize, usize, String) {
    err_bytes(text.as_bytes(), &ReadOptions::default())
}

fn err_bytes(text: &[u8], opts: &ReadOptions) -> (usize, usize, String) {
    match bvh::parse_with(text, opts) {
        Err(Error::Bvh { line, column, message }) => (line, column, message),
        other => panic!("expected a BVH error, got {other:?}\n{}", String::from_utf8_lossy(text)),
    }
}

fn assert_err(text: &str, line: usize, column: usize, needle: &str) {
    let (l, c, m) = err(text);
    assert_eq!((l, c), (line, column), "position of `{m}`\n{text}");
    assert!(m.contains(needle), "`{m}` does not contain `{needle}`");
}

/// [`assert_err`] for each case of the table `table` of `tests/data/bvh_fixtures/`
/// (shared with the Python tests): on the text `text_of(case)`, the case's `line`,
/// `column` and `message`.
fn assert_table_errors(table: &str, text_of: impl Fn(&serde_json::Value) -> String) {
    let cases = fixture_json(table)["cases"].as_array().unwrap().clone();
    assert!(!cases.is_empty(), "{table}");
    for c in &cases {
        let n = |k: &str| c[k].as_u64().unwrap() as usize;
        assert_err(&text_of(c), n("line"), n("column"), c["message"].as_str().unwrap());
    }
}

/// A root with one child and an end site, two frames (`small.bvh`, shared with the
/// Python tests).
const SMALL: &str =
    include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/bvh_fixtures/small.bvh"));

/// Parse-level checks every successfully parsed file must pass.
fn check_consistent(b: &Bvh) {
    assert_eq!(b.motion.len(), b.frames * b.num_channels());
    b.validate().unwrap();
    assert_identical(b, &round_trip(b));
}

// ---------------------------------------------------------------------------------
// Sample clips
// ---------------------------------------------------------------------------------

struct Clip {
    file: &'static str,
    joints: usize,
    end_sites: usize,
    frames: usize,
    frame_time: f64,
    channels: usize,
    root: &'static str,
    root_order: &'static str,
    first: [f64; 3],
    last: f64,
}

const CLIPS: [Clip; 7] = [
    Clip {
        file: "GAMES-105_lab1_walk60.bvh",
        joints: 25,
        end_sites: 5,
        frames: 182,
        frame_time: 0.016667,
        channels: 63,
        root: "RootJoint",
        root_order: "XYZ",
        first: [-0.001735, 0.855388, 0.315499],
        last: 1.565413,
    },
    Clip {
        file: "GAMES-105_lab2_walk_forward.bvh",
        joints: 25,
        end_sites: 5,
        frames: 100,
        frame_time: 0.01,
        channels: 63,
        root: "RootJoint",
        root_order: "XYZ",
        first: [-2.41779, 0.850296, 3.128956],
        last: -1.435666,
    },
    Clip {
        file: "bvhio_example.bvh",
        joints: 23,
        end_sites: 5,
        frames: 2,
        frame_time: 0.033333,
        channels: 57,
        root: "Hips",
        root_order: "ZXY",
        first: [8.03, 35.01, 88.36],
        last: 0.0,
    },
    Clip {
        file: "deep-motion-editing_example.bvh",
        joints: 38,
        end_sites: 7,
        frames: 278,
        frame_time: 0.0083333,
        channels: 96,
        root: "Hips",
        root_order: "ZYX",
        first: [7.1998, 15.3951, -37.2754],
        last: -15.8269,
    },
    Clip {
        file: "fairmotion_sinusoidal.bvh",
        joints: 4,
        end_sites: 0,
        frames: 120,
        frame_time: 0.016666666666666666,
        channels: 15,
        root: "base",
        root_order: "XYZ",
        first: [-3.0, 6.0, 5.0],
        last: 0.0,
    },
    Clip {
        file: "pybvh_humanik_test3.bvh",
        joints: 73,
        end_sites: 13,
        frames: 100,
        frame_time: 0.008333,
        channels: 183,
        root: "Hips",
        root_order: "XYZ",
        first: [1.4015, 0.2202, 34.6818],
        last: -0.0,
    },
    Clip {
        file: "bvh_anim_parser_sword_attack.bvh",
        joints: 36,
        end_sites: 7,
        frames: 598,
        frame_time: 0.00833333,
        channels: 90,
        root: "Hips",
        root_order: "ZXY",
        first: [0.0, 83.5315, 0.0],
        last: -1.24824e-06,
    },
];

#[test]
fn sample_clips_parse_with_header_values() {
    for c in &CLIPS {
        let b = bvh::parse(&data(c.file)).unwrap_or_else(|e| panic!("{}: {e}", c.file));
        assert_eq!(b.joints.len(), c.joints, "{}", c.file);
        assert_eq!(b.joints.iter().filter(|j| j.is_end_site).count(), c.end_sites, "{}", c.file);
        assert_eq!(b.frames, c.frames, "{}", c.file);
        assert_eq!(b.frame_time.to_bits(), c.frame_time.to_bits(), "{}", c.file);
        assert_eq!(b.num_channels(), c.channels, "{}", c.file);
        assert_eq!(b.motion.len(), c.frames * c.channels, "{}", c.file);
        assert_eq!(b.joints[0].name, c.root, "{}", c.file);
        assert_eq!(b.joints[0].parent, None, "{}", c.file);
        assert_eq!(b.rotation_order(0), c.root_order, "{}", c.file);
        assert_eq!(&b.motion[..3], &c.first, "{}", c.file);
        let last = *b.motion.last().unwrap();
        assert_eq!(last.to_bits(), c.last.to_bits(), "{}", c.file);
        assert_eq!(b.name_encoding, NameEncoding::Utf8, "{}", c.file);
        for (i, j) in b.joints.iter().enumerate().skip(1) {
            assert!(j.parent.unwrap() < i, "{}: joint {i}", c.file);
            if j.is_end_site {
                assert!(j.channels.is_empty());
                assert_eq!(j.name, format!("{}_end", b.joints[j.parent.unwrap()].name));
            }
        }
        let offsets = b.channel_offsets();
        assert_eq!(offsets.len(), b.joints.len());
        assert_eq!(offsets[0], 0);
        assert_eq!(offsets[1], 6);
        b.validate().unwrap();
    }
}

#[test]
fn sample_clip_details() {
    let b = bvh::parse(&data("bvhio_example.bvh")).unwrap();
    let names: Vec<&str> = b.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(&names[..5], &["Hips", "Chest", "Neck", "Head", "Head_end"]);
    assert_eq!(b.joints[4].offset, [0.0, 3.87, 0.0]);
    assert_eq!(b.joints[1].offset, [0.0, 5.21, 0.0]);
    assert_eq!(b.joints[5].name, "LeftCollar");
    assert_eq!(b.joints[5].parent, Some(1));
    assert_eq!(b.rotation_order(4), "");
    assert_eq!(
        b.joints[0].channels,
        [
            Channel::Xposition,
            Channel::Yposition,
            Channel::Zposition,
            Channel::Zrotation,
            Channel::Xrotation,
            Channel::Yrotation
        ]
    );

    let f = bvh::parse(&data("fairmotion_sinusoidal.bvh")).unwrap();
    assert!(f.joints.iter().all(|j| !j.is_end_site));
    assert_eq!(f.joints[3].name, "child3");
    assert_eq!(f.joints[3].parent, Some(2));
    // Second row: -89 at column 9 (child2 Xrotation).
    assert_eq!(f.motion[15 + 9], -89.0);

    let d = bvh::parse(&data("deep-motion-editing_example.bvh")).unwrap();
    assert!((1..d.joints.len())
        .filter(|&j| !d.joints[j].is_end_site)
        .all(|j| d.rotation_order(j) == "ZYX"));
}

#[test]
fn sample_clips_round_trip_bit_exact() {
    for c in &CLIPS {
        let b = bvh::parse(&data(c.file)).unwrap();
        let text = bvh::write(&b, &WriteOptions::default());
        let back = bvh::parse(text.as_bytes()).unwrap_or_else(|e| panic!("{}: {e}", c.file));
        assert_identical(&b, &back);
        // Writing is deterministic and idempotent.
        assert_eq!(text, bvh::write(&back, &WriteOptions::default()));
        // The name lines are written back unchanged (only indentation differs).
        let source = String::from_utf8(data(c.file)).unwrap();
        assert_eq!(name_lines(&text), name_lines(&source), "{}", c.file);
        assert_eq!(name_lines(&text).len(), c.joints, "{}", c.file);
    }
}

/// The `ROOT`, `JOINT` and `End Site` lines of a file, without surrounding blanks.
fn name_lines(text: &str) -> Vec<&str> {
    text.lines()
        .map(|l| l.trim_matches([' ', '\t']))
        .filter(|l| l.starts_with("ROOT") || l.starts_with("JOINT") || l.starts_with("End"))
        .collect()
}

#[test]
fn sample_clips_round_trip_with_six_decimals() {
    for c in &CLIPS {
        let b = bvh::parse(&data(c.file)).unwrap();
        let text = bvh::write(&b, &WriteOptions { decimals: Some(6) });
        let back = bvh::parse(text.as_bytes()).unwrap();
        assert_eq!(back.joints.len(), b.joints.len());
        assert_eq!(back.frames, b.frames);
        assert_eq!(back.frame_time.to_bits(), b.frame_time.to_bits(), "frame time is always exact");
        for (x, y) in b.joints.iter().zip(&back.joints) {
            assert_eq!((&x.name, x.parent, &x.channels), (&y.name, y.parent, &y.channels));
            for k in 0..3 {
                assert!((x.offset[k] - y.offset[k]).abs() <= 1e-6);
            }
        }
        for (x, y) in b.motion.iter().zip(&back.motion) {
            assert!((x - y).abs() <= 1e-6, "{x} vs {y}");
        }
    }
}

#[test]
fn writer_format() {
    let b = ok(SMALL);
    let text = bvh::write(&b, &WriteOptions::default());
    let expected = "HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Chest
\t{
\t\tOFFSET 0 5.21 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 3.87 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.033333
1 2 3 4 5 6 7 8 9
1.5 2.5 3.5 4.5 5.5 6.5 7.5 8.5 9.25
";
    assert_eq!(text, expected);
    let fixed = bvh::write(&b, &WriteOptions { decimals: Some(2) });
    assert!(fixed.contains("\t\tOFFSET 0.00 5.21 0.00\n"));
    assert!(fixed.contains("\n1.50 2.50 3.50 4.50 5.50 6.50 7.50 8.50 9.25\n"));
    assert!(fixed.contains("Frame Time: 0.033333\n"));
}

// ---------------------------------------------------------------------------------
// Edge cases that must parse
// ---------------------------------------------------------------------------------

#[test]
fn names_orders_positions_and_leaves() {
    let b = ok("HIERARCHY
ROOT mixamorig:Hips {
OFFSET 1 2 3 CHANNELS 3 Xposition Yposition Zposition
JOINT mixamorig:Spine.001 {
OFFSET 0 1E-05 +2.5 CHANNELS 4 Yposition Zrotation Xrotation Yrotation
JOINT 3 { OFFSET -0 0 0 CHANNELS 2 Yrotation Xrotation }
}
JOINT leaf { OFFSET 0 0 1 CHANNELS 1 Zrotation }
}
MOTION
Frames:1
Frame Time:0.5
10 20 30 40 50 60 70 80 90 100
");
    let names: Vec<&str> = b.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["mixamorig:Hips", "mixamorig:Spine.001", "3", "leaf"]);
    assert_eq!(
        b.joints.iter().map(|j| j.parent).collect::<Vec<_>>(),
        [None, Some(0), Some(1), Some(0)]
    );
    assert_eq!(b.joints[1].offset, [0.0, 1e-5, 2.5]);
    assert_eq!(b.joints[2].offset[0].to_bits(), (-0.0f64).to_bits());
    assert!(b.joints.iter().all(|j| !j.is_end_site));
    assert_eq!(b.rotation_order(0), "");
    assert_eq!(b.rotation_order(1), "ZXY");
    assert_eq!(b.rotation_order(2), "YX");
    assert_eq!(b.rotation_order(3), "Z");
    assert_eq!(b.channel_offsets(), [0, 3, 7, 9]);
    assert_eq!((b.frames, b.frame_time), (1, 0.5));
    assert_eq!(b.motion, [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0]);
    check_consistent(&b);

    // Position channel on a non-root joint replaces only its own component.
    let (rot, trans) = b.local_pose();
    assert_eq!(trans[0], [10.0, 20.0, 30.0]);
    assert_eq!(trans[1], [0.0, 40.0, 2.5]);
    assert_eq!(rot[0], [0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn several_roots() {
    let b = ok("HIERARCHY
ROOT A
{
\tOFFSET 0 0 0
\tCHANNELS 1 Xrotation
\tEnd Site
\t{
\t\tOFFSET 0 1 0
\t}
}
ROOT B
{
\tOFFSET 5 0 0
\tCHANNELS 2 Xposition Zrotation
\tJOINT C
\t{
\t\tOFFSET 0 1 0
\t\tCHANNELS 1 Yrotation
\t}
}
MOTION
Frames: 2
Frame Time: 0.1
1 2 3 4
5 6 7 8
");
    assert_eq!(
        b.joints.iter().map(|j| j.parent).collect::<Vec<_>>(),
        [None, Some(0), None, Some(2)]
    );
    assert_eq!(b.joints[1].name, "A_end");
    assert!(b.joints[1].is_end_site);
    assert_eq!(b.motion, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
    check_consistent(&b);
}

#[test]
fn line_ends_blank_lines_and_whitespace() {
    let lf = SMALL.to_string();
    let reference = ok(&lf);
    let variants = [
        lf.replace('\n', "\r\n"),
        lf.replace('\n', "\r"),
        lf.replace('\n', " \t \n\n"),
        lf.replace(' ', "\t"),
        lf.replace("1 2 3", "1\t 2\t\t3"),
        lf.replace("Frames: 2", "Frames:2").replace("Frame Time: ", "Frame Time:"),
        lf.replace("Frames: 2", "Frames:\n 2"),
        lf.replace("\n{", " {").replace("\n  }", " }"),
        lf.replace("\n1.5", "\n\n   \n1.5").replace("9.25\n", "9.25"),
        lf.replace("HIERARCHY", "\u{FEFF}HIERARCHY"),
        lf.replace("Hips\n{", "Hips{").replace("}\n}", "}}"),
        lf.replace(
            "OFFSET 0 5.21 0\n    CHANNELS 3 Zrotation Xrotation Yrotation",
            "CHANNELS 3 Zrotation Xrotation Yrotation OFFSET 0 5.21 0",
        ),
        lf.replace("End Site", "end site")
            .replace("OFFSET", "offset")
            .replace("Xposition", "XPOSITION"),
        lf.replace("1 2 3", "1e0 2.0E+00 +3"),
    ];
    for v in &variants {
        assert_identical(&reference, &ok(v));
    }
}

#[test]
fn cr_only_errors_count_lines() {
    let text = SMALL.replace('\n', "\r").replace("5.21", "x");
    let (line, column, _) = err(&text);
    assert_eq!((line, column), (8, 14));
    let text = SMALL.replace('\n', "\r\n").replace("5.21", "x");
    assert_eq!(err(&text).0, 8);
}

#[test]
fn zero_channels_and_zero_frames() {
    let b = ok("HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 0\nJOINT S { OFFSET 1 0 0 }\n}\nMOTION\nFrames: 5\nFrame Time: 0.1\n\n\n");
    assert_eq!(b.num_channels(), 0);
    assert_eq!(b.frames, 5);
    assert!(b.motion.is_empty());
    check_consistent(&b);
    let (rot, trans) = b.local_pose();
    assert_eq!(rot.len(), 10);
    assert_eq!(trans[3], [1.0, 0.0, 0.0]);
    assert!(!bvh::write(&b, &WriteOptions::default()).contains("CHANNELS"));

    let b = ok("HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n");
    assert_eq!((b.frames, b.motion.len()), (0, 0));
    check_consistent(&b);
    let (rot, _) = b.local_pose();
    assert!(rot.is_empty());
    // A huge frame count without channels allocates nothing.
    let b = ok("HIERARCHY ROOT R { OFFSET 0 0 0 } MOTION Frames: 99999999999 Frame Time: 0.1");
    assert_eq!(b.frames, 99_999_999_999);
}

#[test]
fn frame_count_mismatch_option() {
    let accept = ReadOptions { accept_frame_count_mismatch: true };
    let fewer = SMALL.replace("Frames: 2", "Frames: 3");
    let b = bvh::parse_with(fewer.as_bytes(), &accept).unwrap();
    assert_eq!(b.frames, 2);
    let more = SMALL.replace("Frames: 2", "Frames: 1");
    let b = bvh::parse_with(more.as_bytes(), &accept).unwrap();
    assert_eq!(b.frames, 2);
    assert_eq!(b.motion.len(), 18);
    check_consistent(&b);
    // Rows must still be well-formed.
    let bad = more.replace("9.25", "9.25 1");
    assert_eq!(err_bytes(bad.as_bytes(), &accept).0, 20);
}

#[test]
fn huge_frame_count_fails_fast() {
    let text = SMALL.replace("Frames: 2", "Frames: 99999999999");
    let start = Instant::now();
    let (line, column, message) = err(&text);
    assert!(start.elapsed() < Duration::from_secs(1));
    assert_eq!((line, column), (17, 9));
    assert!(message.contains("declares 99999999999 frames but 2 frame rows follow"), "{message}");
    let b = bvh::parse_with(text.as_bytes(), &ReadOptions { accept_frame_count_mismatch: true })
        .unwrap();
    assert_eq!(b.frames, 2);
    let text = SMALL.replace("Frames: 2", "Frames: 999999999999999999999999999");
    assert_err(&text, 17, 9, "too large");
}

#[test]
fn deep_nesting_has_no_recursion() {
    let depth = 100_000;
    let mut text = String::from("HIERARCHY\n");
    for i in 0..depth {
        text.push_str(if i == 0 { "ROOT" } else { "JOINT" });
        text.push_str(&format!(" j{i} {{ OFFSET 0 1 0 CHANNELS 1 Zrotation\n"));
    }
    text.push_str("End Site { OFFSET 0 1 0 }\n");
    text.push_str(&"}".repeat(depth));
    text.push_str("\nMOTION\nFrames: 1\nFrame Time: 1\n");
    text.push_str(&vec!["1"; depth].join(" "));
    let b = ok(&text);
    assert_eq!(b.joints.len(), depth + 1);
    assert_eq!(b.joints[depth].parent, Some(depth - 1));
    let written = bvh::write(&b, &WriteOptions::default());
    // Indentation is capped, so the output stays linear in size.
    assert!(written.len() < 500 * depth, "{}", written.len());
    assert_identical(&b, &bvh::parse(written.as_bytes()).unwrap());
    // A missing brace at depth.
    let unclosed = text.replace(&"}".repeat(depth), &"}".repeat(depth - 1));
    assert_err(
        &unclosed,
        depth + 4,
        1,
        "expected `}` closing joint `j0`, or `JOINT` or `End Site`, found `MOTION`",
    );
    let truncated = &unclosed[..unclosed.find("\nMOTION").unwrap()];
    assert_err(
        truncated,
        depth + 3,
        depth,
        "unexpected end of file: expected `}` closing joint `j0`",
    );
}

// ---------------------------------------------------------------------------------
// Malformed input and reported positions
// ---------------------------------------------------------------------------------

#[test]
fn error_positions_and_messages() {
    assert_table_errors("malformed.json", |c| c["text"].as_str().unwrap().to_owned());
    assert_err(
        &SMALL[..SMALL.find("}\nMOTION").unwrap()],
        15,
        1,
        "unexpected end of file: expected `}` closing joint `Hips`",
    );
}

#[test]
fn edits_of_small_give_their_errors() {
    // Hierarchy, header and frame rows: each `old` of `SMALL` replaced by `new`.
    assert_table_errors("small_edits.json", |c| {
        let (old, new) = (c["old"].as_str().unwrap(), c["new"].as_str().unwrap());
        assert!(SMALL.contains(old), "`{old}` is not in SMALL");
        SMALL.replace(old, new)
    });
}

#[test]
fn invalid_utf8() {
    let mut text = SMALL.as_bytes().to_vec();
    let at = SMALL.find("4.5").unwrap();
    text[at] = 0xFF;
    assert_eq!(err_bytes(&text, &ReadOptions::default()).0, 20);
    // Invalid UTF-8 in a keyword or a number is an error at that token.
    let mut text = SMALL.as_bytes().to_vec();
    let at = SMALL.find("OFFSET 0 5.21").unwrap();
    text[at + 1] = 0xC3;
    let (line, column, message) = err_bytes(&text, &ReadOptions::default());
    assert_eq!((line, column), (8, 5), "{message}");
    // Columns count characters.
    let text = SMALL.replace("Chest\n  {", "Ch\u{e9}st {").replace("5.21", "?");
    let (line, column, _) = err(&text);
    assert_eq!((line, column), (7, 14));
}

// ---------------------------------------------------------------------------------
// Names
// ---------------------------------------------------------------------------------

fn names(b: &Bvh) -> Vec<&str> {
    b.joints.iter().map(|j| j.name.as_str()).collect()
}

/// A 3ds Max Biped-style hierarchy in the writer's own layout (`biped.bvh`, shared
/// with the Python tests): names with spaces, a named and a plain `End Site`.
fn biped() -> String {
    fixture("biped.bvh")
}

#[test]
fn names_run_to_the_end_of_the_line() {
    // Written back byte for byte.
    let biped = biped();
    let plain = ok(&biped);
    assert_eq!(names(&plain)[4], "Bip01 R Thigh");
    assert_eq!(bvh::write(&plain, &WriteOptions::default()), biped);
    // A name with a tab and trailing blanks, and braces on the name lines.
    let odd = biped
        .replace("Bip01 L Thigh\n\t\t{", "Bip01 L Thigh {")
        .replace("JOINT Bip01 R Thigh\n", "JOINT  Bip01\tR  Thigh \t\n");
    let b = ok(&odd);
    assert_eq!(
        names(&b),
        [
            "Bip01",
            "Bip01 Pelvis",
            "Bip01 L Thigh",
            "Bip01 L Toe0Nub",
            "Bip01\tR  Thigh",
            "Bip01\tR  Thigh_end",
        ]
    );
    assert_eq!(
        b.joints.iter().map(|j| j.parent).collect::<Vec<_>>(),
        [None, Some(0), Some(1), Some(2), Some(1), Some(4)]
    );
    assert_eq!(
        b.joints.iter().map(|j| j.is_end_site).collect::<Vec<_>>(),
        [false, false, false, true, false, true]
    );
    assert_eq!(b.joints[2].offset, [1.0, -2.0, 0.0]);
    assert_eq!(b.num_channels(), 15);
    check_consistent(&b);
    // The same file with CRLF and CR-only line ends, and with a trailing `{` or `}`
    // on the name lines.
    for variant in [
        odd.replace('\n', "\r\n"),
        odd.replace('\n', "\r"),
        odd.replace("Pelvis\n\t{", "Pelvis{"),
        odd.replace("Toe0Nub\n\t\t\t{", "Toe0Nub \t{"),
    ] {
        assert_identical(&b, &ok(&variant));
    }
    // Written back: the same name lines (the writer normalises indentation only).
    let text = bvh::write(&b, &WriteOptions::default());
    let lines = name_lines(&text);
    assert_eq!(
        lines,
        [
            "ROOT Bip01",
            "JOINT Bip01 Pelvis",
            "JOINT Bip01 L Thigh",
            "End Site Bip01 L Toe0Nub",
            "JOINT Bip01\tR  Thigh",
            "End Site",
        ]
    );
}

#[test]
fn one_line_hierarchies_keep_their_tokens() {
    // The name ends at the first brace; whatever follows on the line is read as before.
    let b = ok("HIERARCHY\nROOT a b { OFFSET 0 0 0 CHANNELS 1 Xrotation JOINT c d{OFFSET 1 0 0} \
                End Site e f { OFFSET 0 1 0 } End Site { OFFSET 0 0 1 } }\n\
                MOTION Frames: 1 Frame Time: 1\n5\n");
    assert_eq!(names(&b), ["a b", "c d", "e f", "a b_end"]);
    assert_eq!(
        b.joints.iter().map(|j| j.parent).collect::<Vec<_>>(),
        [None, Some(0), Some(0), Some(0)]
    );
    check_consistent(&b);
    // A name may stand on the line after `ROOT` / `JOINT` (it did before); an
    // `End Site` name must be on the `Site` line.
    let b = ok("HIERARCHY\nROOT\n  Hips\n{\nOFFSET 0 0 0\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n\
                MOTION\nFrames: 0\nFrame Time: 1\n");
    assert_eq!(names(&b), ["Hips", "Hips_end"]);
    // The errors of names in the wrong place are in `malformed.json`
    // (`error_positions_and_messages`).
}

#[test]
fn generated_end_site_names_are_unique() {
    let table = fixture_json("end_site_names.json");
    for (file, want) in table["files"].as_object().unwrap() {
        let text = fixture(file);
        let b = ok(&text);
        let list = |k: &str| want[k].as_array().unwrap().clone();
        let want_names: Vec<String> =
            list("names").iter().map(|n| n.as_str().unwrap().to_owned()).collect();
        let flags: Vec<bool> = list("end_site").iter().map(|f| f.as_bool().unwrap()).collect();
        assert_eq!(names(&b), want_names, "{file}");
        assert_eq!(b.joints.iter().map(|j| j.is_end_site).collect::<Vec<_>>(), flags, "{file}");
        check_consistent(&b);
        // Written back byte for byte: the generated names as plain `End Site`s.
        assert_eq!(bvh::write(&b, &WriteOptions::default()), text, "{file}");
        assert_eq!(bvh::write_bytes(&b, &WriteOptions::default()), text.as_bytes(), "{file}");
    }
}

#[test]
fn duplicate_names_are_kept() {
    let text = "HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tJOINT Leg
\t{
\t\tOFFSET 1 0 0
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -1 0
\t\t}
\t}
\tJOINT Leg
\t{
\t\tOFFSET -1 0 0
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -1 0
\t\t}
\t}
\tEnd Site Leg
\t{
\t\tOFFSET 0 1 0
\t}
}
MOTION
Frames: 0
Frame Time: 1
";
    let b = ok(text);
    assert_eq!(names(&b), ["Hips", "Leg", "Leg_end", "Leg", "Leg_end_2", "Leg"]);
    check_consistent(&b);
    assert_eq!(bvh::write(&b, &WriteOptions::default()), text);
}

#[test]
fn end_site_names_that_look_generated() {
    // `End Site Head_end` under `Head` is the name a plain `End Site` gets: it reads
    // the same and is written as a plain `End Site`.
    let named = SMALL.replace("    End Site\n", "    End Site Chest_end\n");
    let b = ok(&named);
    assert_identical(&b, &ok(SMALL));
    assert_eq!(
        bvh::write(&b, &WriteOptions::default()),
        bvh::write(&ok(SMALL), &WriteOptions::default())
    );
    // Hand-built end sites whose names the reader would not regenerate are written
    // with their names, duplicates included; everything reads back identically.
    let offsets = [0.0; 3];
    let end = |name: &str, parent| Joint {
        name: name.into(),
        parent: Some(parent),
        offset: offsets,
        channels: Vec::new(),
        is_end_site: true,
    };
    let cases: [&[&str]; 5] = [
        &["a_end_2"],
        &["a_end", "a_end"],
        &["a_end_3", "a_end_2", "a_end"],
        &["a_end_02", "a_end_1", "a_end_x"],
        &["b", "a_end", "a_end_2", "b_end"],
    ];
    for ends in cases {
        let mut joints = vec![Joint {
            name: "a".into(),
            parent: None,
            offset: offsets,
            channels: vec![Channel::Yrotation],
            is_end_site: false,
        }];
        joints.extend(ends.iter().map(|n| end(n, 0)));
        let b = Bvh {
            joints,
            frame_time: 1.0,
            frames: 1,
            motion: vec![3.0],
            name_encoding: NameEncoding::Utf8,
        };
        b.validate().unwrap();
        assert_identical(&b, &round_trip(&b));
        let text = bvh::write(&b, &WriteOptions::default());
        // Each end site is written plain exactly when the reader regenerates its name.
        let plain = text.matches("End Site\n").count();
        let expected = match ends {
            // The second `a_end` can only be named; then so must the first be.
            ["a_end", "a_end"] => 0,
            // `a_end_2` is what the reader gives the second when the others are named.
            ["a_end_3", "a_end_2", "a_end"] => 1,
            ["b", "a_end", "a_end_2", "b_end"] => 2,
            _ => 0,
        };
        assert_eq!(plain, expected, "{ends:?}\n{text}");
    }
}

/// The Latin-1 bytes of `s` (all characters at most U+00FF).
fn latin1(s: &str) -> Vec<u8> {
    s.chars().map(|c| u8::try_from(c).unwrap()).collect()
}

/// `SMALL` with the joint name `Chest` replaced by `name`, as bytes.
fn small_named(name: &[u8]) -> Vec<u8> {
    let (head, tail) = SMALL.split_once("Chest").unwrap();
    [head.as_bytes(), name, tail.as_bytes()].concat()
}

#[test]
fn latin1_names_are_read_and_written_byte_for_byte() {
    // `\xE9` alone is not UTF-8: the file's names are Latin-1 (`é` is U+00E9).
    let input = small_named(b"Ch\xE9st Caf\xE9 \xA0\x85");
    let b = bvh::parse(&input).unwrap();
    assert_eq!(b.name_encoding, NameEncoding::Latin1);
    assert_eq!(b.joints[1].name, "Ch\u{e9}st Caf\u{e9} \u{a0}\u{85}");
    assert_eq!(b.joints[2].name, "Ch\u{e9}st Caf\u{e9} \u{a0}\u{85}_end");
    check_consistent(&b);
    let out = bvh::write_bytes(&b, &WriteOptions::default());
    let name_line = |t: &[u8]| -> Vec<u8> {
        let at = t.windows(6).position(|w| w == b"JOINT ").unwrap();
        let end = at + t[at..].iter().position(|&c| c == b'\n').unwrap();
        t[at..end].to_vec()
    };
    assert_eq!(name_line(&out), b"JOINT Ch\xE9st Caf\xE9 \xA0\x85");
    assert_eq!(name_line(&out), name_line(&input));
    // The text form holds the characters.
    assert!(bvh::write(&b, &WriteOptions::default()).contains("JOINT Ch\u{e9}st Caf\u{e9}"));

    // One invalid name makes all names Latin-1, valid UTF-8 ones too: UTF-8 `é`
    // (C3 A9) reads as `Ã©` and is written back as the same two bytes.
    let mixed: String = small_named(b"\xFF\xFEx").into_iter().map(char::from).collect();
    let mixed = latin1(&mixed.replacen("Hips", "H\u{c3}\u{a9}", 1));
    let b = bvh::parse(&mixed).unwrap();
    assert_eq!(b.name_encoding, NameEncoding::Latin1);
    assert_eq!(names(&b), ["H\u{c3}\u{a9}", "\u{ff}\u{fe}x", "\u{ff}\u{fe}x_end"]);
    check_consistent(&b);
    let out = bvh::write_bytes(&b, &WriteOptions::default());
    assert!(out.windows(8).any(|w| w == b"ROOT H\xC3\xA9"));
    assert!(out.windows(9).any(|w| w == b"JOINT \xFF\xFEx"));

    // Valid UTF-8 names stay UTF-8.
    let b = bvh::parse(&small_named("Brust \u{65e5}\u{672c}".as_bytes())).unwrap();
    assert_eq!(b.name_encoding, NameEncoding::Utf8);
    assert_eq!(b.joints[1].name, "Brust \u{65e5}\u{672c}");
    check_consistent(&b);

    // Other Latin-1 bytes and overlong / surrogate UTF-8 forms are Latin-1 too.
    for raw in [&b"\xC3"[..], b"\xED\xA0\x80x", b"\xF8\x88\x80\x80\x80", b"\x80"] {
        let input = small_named(raw);
        let b = bvh::parse(&input).unwrap();
        assert_eq!(b.name_encoding, NameEncoding::Latin1);
        let expected: String = raw.iter().map(|&c| char::from(c)).collect();
        assert_eq!(b.joints[1].name, expected);
        check_consistent(&b);
        let out = bvh::write_bytes(&b, &WriteOptions::default());
        assert_eq!(name_line(&out), name_line(&input));
    }
}

#[test]
fn large_motions_are_written_in_parts_from_borrowed_values() {
    // Latin-1 names and enough frames for the rows to be written in several pieces.
    let mut b = bvh::parse(&small_named(b"Ch\xE9st")).unwrap();
    let nch = b.num_channels();
    let frames = 3 * (1 << 16) / nch + 17;
    let mut rng = XorShift(7);
    b.motion = (0..frames * nch).map(|_| rng.uniform(-180.0, 180.0)).collect();
    b.motion[5] = 0.25; // short and exact numbers among the full-precision ones
    b.motion[6] = -0.0;
    b.frames = frames;
    let opts = WriteOptions::default();
    let text = bvh::write(&b, &opts);
    assert_eq!(
        text.lines().count(),
        text.lines().position(|l| l.starts_with("Frame Time")).unwrap() + 1 + frames
    );
    let owned = bvh::write_bytes(&b, &opts);
    assert_eq!(owned, latin1(&text));
    // The same file from a borrowed copy of the values, and from its parts.
    let values = b.motion.clone();
    let borrowed = Bvh {
        joints: b.joints.clone(),
        frame_time: b.frame_time,
        frames,
        motion: values.as_slice(),
        name_encoding: b.name_encoding,
    };
    borrowed.validate().unwrap();
    let parts = bvh::write_bytes_parts(&borrowed, &opts);
    let mut joined = vec![0; parts.len()];
    parts.copy_to(&mut joined);
    assert_eq!(joined, owned);
    assert_eq!(bvh::write_bytes(&borrowed, &opts), owned);
    assert_identical(&bvh::parse(&joined).unwrap(), &b);
}

#[test]
fn latin1_encoding_is_only_kept_where_the_reader_detects_it() {
    let mut b = bvh::parse(&small_named(b"Ch\xE9st")).unwrap();
    assert_eq!(b.written_name_encoding(), NameEncoding::Latin1);
    // Renamed to ASCII, or to `Ã©` (whose Latin-1 bytes are UTF-8 `é`), or with a
    // character Latin-1 lacks: written as UTF-8, names intact, and `validate` says
    // the Latin-1 flag would not survive.
    for name in ["Chest", "Ch\u{c3}\u{a9}st", "Ch\u{e9}st \u{65e5}"] {
        b.joints[1].name = name.into();
        b.joints[2].name = format!("{name}_end");
        assert_eq!(b.written_name_encoding(), NameEncoding::Utf8, "{name}");
        assert!(b.validate().is_err());
        let back = bvh::parse(&bvh::write_bytes(&b, &WriteOptions::default())).unwrap();
        assert_eq!(back.name_encoding, NameEncoding::Utf8);
        assert_eq!(names(&back), names(&b));
    }
}

#[test]
fn bom_is_skipped() {
    let with_bom = [b"\xEF\xBB\xBF".as_slice(), SMALL.as_bytes()].concat();
    let b = bvh::parse(&with_bom).unwrap();
    assert_identical(&b, &ok(SMALL));
    assert_eq!(b.joints[0].name, "Hips");
    // Not written back.
    assert!(bvh::write(&b, &WriteOptions::default()).starts_with("HIERARCHY\n"));
    // Only a leading BOM: elsewhere U+FEFF is part of a name.
    let b = ok(&SMALL.replace("Chest", "\u{feff}Chest"));
    assert_eq!(b.joints[1].name, "\u{feff}Chest");
}

#[test]
fn truncation_at_every_byte() {
    let full = SMALL.as_bytes();
    let last_token = SMALL.rfind("9.25").unwrap();
    let accept = ReadOptions { accept_frame_count_mismatch: true };
    for cut in 0..=full.len() {
        let r = bvh::parse(&full[..cut]);
        match &r {
            Ok(b) => {
                assert!(cut > last_token, "cut at {cut} parsed: {b:?}");
                check_consistent(b);
            }
            Err(Error::Bvh { line, column, .. }) => {
                assert!(cut <= last_token, "cut at {cut} failed: {r:?}");
                assert!(*line >= 1 && *column >= 1);
            }
            Err(e) => panic!("non-BVH error {e}"),
        }
        if let Ok(b) = bvh::parse_with(&full[..cut], &accept) {
            check_consistent(&b);
        }
    }
    // Cut right after the first row: the frame count disagrees.
    let first_row_end = SMALL.find("9\n").unwrap() + 1;
    assert_eq!(err_bytes(&full[..first_row_end], &ReadOptions::default()).0, 17);
    assert_eq!(bvh::parse_with(&full[..first_row_end], &accept).unwrap().frames, 1);
}

#[test]
fn truncation_of_sample_clips_at_token_boundaries() {
    for file in ["bvhio_example.bvh", "fairmotion_sinusoidal.bvh"] {
        let full = data(file);
        let last_token = full.iter().rposition(|b| !b.is_ascii_whitespace()).unwrap();
        let last_token =
            full[..last_token].iter().rposition(|b| b.is_ascii_whitespace()).unwrap() + 1;
        for cut in 0..full.len() {
            let boundary =
                full[cut].is_ascii_whitespace() || cut == 0 || full[cut - 1].is_ascii_whitespace();
            if !boundary {
                continue;
            }
            let r = bvh::parse(&full[..cut]);
            assert_eq!(r.is_ok(), cut > last_token, "{file} cut at {cut}: {r:?}");
        }
    }
}

#[test]
fn random_bytes_are_rejected() {
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    for _ in 0..4000 {
        let len = rng.below(300);
        let bytes: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
        assert!(matches!(bvh::parse(&bytes), Err(Error::Bvh { .. })));
    }
}

#[test]
fn random_token_soup_never_panics() {
    const WORDS: [&str; 26] = [
        "HIERARCHY",
        "ROOT",
        "JOINT",
        "End",
        "Site",
        "{",
        "}",
        "OFFSET",
        "CHANNELS",
        "0",
        "1",
        "3",
        "6",
        "1.5",
        "-2e3",
        "Xrotation",
        "Yposition",
        "Zrotation",
        "MOTION",
        "Frames:",
        "Frame",
        "Time:",
        "\n",
        "\r",
        "x",
        "Frames:1",
    ];
    let mut rng = XorShift(12345);
    let mut parsed = 0;
    for i in 0..4000 {
        // Start most inputs with a plausible prefix to get deeper into the grammar.
        let mut text =
            String::from(if i % 2 == 0 { "HIERARCHY ROOT a { OFFSET 0 0 0 " } else { "" });
        for _ in 0..rng.below(60) {
            text.push_str(WORDS[rng.below(WORDS.len())]);
            text.push(' ');
        }
        if let Ok(b) = bvh::parse(text.as_bytes()) {
            parsed += 1;
            check_consistent(&b);
        }
    }
    assert!(parsed < 4000);
}

#[test]
fn random_mutations_never_panic() {
    let sources = [SMALL.as_bytes().to_vec(), data("bvhio_example.bvh")];
    const INTERESTING: &[u8] = b" \t\r\n{}-+.eE0123456789:";
    let mut rng = XorShift(0xDEAD_BEEF);
    let mut accepted = 0;
    for i in 0..3000 {
        let mut text = sources[i % 2].clone();
        for _ in 0..1 + rng.below(4) {
            let at = rng.below(text.len() + 1);
            match rng.below(5) {
                0 if at < text.len() => text[at] = rng.next_u64() as u8,
                1 if at < text.len() => text[at] = INTERESTING[rng.below(INTERESTING.len())],
                2 if at < text.len() => {
                    text.remove(at);
                }
                3 => text.insert(at, INTERESTING[rng.below(INTERESTING.len())]),
                _ => {
                    let end = (at + rng.below(20)).min(text.len());
                    let piece = text[at..end].to_vec();
                    let to = rng.below(text.len() + 1);
                    text.splice(to..to, piece);
                }
            }
        }
        match bvh::parse(&text) {
            Ok(b) => {
                accepted += 1;
                check_consistent(&b);
            }
            Err(Error::Bvh { line, column, .. }) => assert!(line >= 1 && column >= 1),
            Err(e) => panic!("non-BVH error {e}"),
        }
    }
    // Some mutations (a digit changed) keep the file valid, most do not.
    assert!(accepted > 0 && accepted < 3000, "{accepted}");
}

// ---------------------------------------------------------------------------------
// Local pose
// ---------------------------------------------------------------------------------

#[test]
fn local_pose_composes_channels_in_order() {
    let b = ok("HIERARCHY
ROOT r { OFFSET 1 2 3 CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT a { OFFSET 0 1 0 CHANNELS 3 Yrotation Xrotation Zrotation
    JOINT b { OFFSET 4 5 6 CHANNELS 1 Yposition End Site { OFFSET 0 1 0 } }
  }
}
MOTION
Frames: 2
Frame Time: 0.1
10 20 30 30 45 60 -10 100 170 7
0 0 0 0 0 0 0 0 0 -7
");
    let (rot, trans) = b.local_pose();
    assert_eq!((rot.len(), trans.len()), (8, 8));
    let d = |v: f64| v.to_radians();
    let zxy = euler::to_quat(&EulerSeq::parse("ZXY").unwrap(), &[d(30.0), d(45.0), d(60.0)]);
    let yxz = euler::to_quat(&EulerSeq::parse("YXZ").unwrap(), &[d(-10.0), d(100.0), d(170.0)]);
    assert!(close(&rot[0], &zxy, 1e-15), "{:?} {:?}", rot[0], zxy);
    assert!(close(&rot[1], &yxz, 1e-15));
    assert_eq!(rot[2], [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(rot[3], [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(trans[0], [10.0, 20.0, 30.0]);
    assert_eq!(trans[1], [0.0, 1.0, 0.0]);
    assert_eq!(trans[2], [4.0, 7.0, 6.0]);
    assert_eq!(trans[3], [0.0, 1.0, 0.0]);
    // The translations alone, without the rotations.
    let mut alone = vec![0.0; 24];
    bvh::decode_translations(&b.joints, &b.motion, &mut alone).unwrap();
    assert_eq!(&alone[..12], &[10.0, 20.0, 30.0, 0.0, 1.0, 0.0, 4.0, 7.0, 6.0, 0.0, 1.0, 0.0]);
    assert_eq!(&alone[18..21], &[4.0, -7.0, 6.0]);
    assert!(bvh::decode_translations(&b.joints, &b.motion, &mut alone[..21]).is_err());
    assert!(bvh::decode_translations(&b.joints, &b.motion[..9], &mut alone).is_err());
    // Second frame.
    assert!(rot[4..8].iter().all(|q| *q == [0.0, 0.0, 0.0, 1.0]));
    assert_eq!(trans[4], [0.0, 0.0, 0.0]);
    assert_eq!(trans[6], [4.0, -7.0, 6.0]);
    // A single rotation of 90 degrees about x.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let one = ok("HIERARCHY ROOT r { OFFSET 0 0 0 CHANNELS 1 Xrotation } MOTION Frames: 1 Frame Time: 1\n90\n");
    assert!(close(&one.local_pose().0[0], &[h, 0.0, 0.0, h], 1e-15));
}

#[test]
fn local_pose_parallel_matches_sequential() {
    // 2000 frames x 25 joints is above the parallel threshold; compare every entry
    // with a direct computation.
    let base = bvh::parse(&data("GAMES-105_lab1_walk60.bvh")).unwrap();
    let mut b = base.clone();
    let nch = b.num_channels();
    b.frames = 2000;
    b.motion = (0..b.frames * nch)
        .map(|k| base.motion[k % base.motion.len()] + (k / base.motion.len()) as f64)
        .collect();
    let (rot, trans) = b.local_pose();
    let offsets = b.channel_offsets();
    let nj = b.joints.len();
    for f in (0..b.frames).step_by(7) {
        for (j, joint) in b.joints.iter().enumerate() {
            let row = &b.motion[f * nch + offsets[j]..];
            let order = b.rotation_order(j);
            let rot_cols: Vec<usize> =
                (0..joint.channels.len()).filter(|&k| joint.channels[k].is_rotation()).collect();
            let expected = if order.is_empty() {
                [0.0, 0.0, 0.0, 1.0]
            } else {
                let angles: Vec<f64> = rot_cols.iter().map(|&k| row[k].to_radians()).collect();
                euler::to_quat(&EulerSeq::parse(&order).unwrap(), &angles)
            };
            assert!(close(&rot[f * nj + j], &expected, 1e-14), "frame {f} joint {j}");
            let mut t = joint.offset;
            for (k, c) in joint.channels.iter().enumerate() {
                if !c.is_rotation() {
                    t[c.axis()] = row[k];
                }
            }
            assert_eq!(trans[f * nj + j], t);
        }
    }
}

// ---------------------------------------------------------------------------------
// Writer on hand-built values
// ---------------------------------------------------------------------------------

fn joint(name: &str, parent: Option<usize>, channels: &[Channel], is_end_site: bool) -> Joint {
    Joint {
        name: name.into(),
        parent,
        offset: [1.0, -0.0, 2.5e-7],
        channels: channels.to_vec(),
        is_end_site,
    }
}

#[test]
fn writer_handles_extreme_values_and_odd_structures() {
    let values =
        [0.0, -0.0, 5e-324, -1.7976931348623157e308, 1e-300, 0.1 + 0.2, 123456789.125, -1e16, 1e15];
    let b = Bvh {
        joints: vec![joint("r", None, &Channel::ALL, false), joint("r_end", Some(0), &[], true)],
        frame_time: 1.0 / 120.0,
        frames: 3,
        motion: (0..18).map(|k| values[k % values.len()]).collect(),
        name_encoding: NameEncoding::Utf8,
    };
    b.validate().unwrap();
    let text = bvh::write(&b, &WriteOptions::default());
    assert!(text.len() < 800, "{text}");
    assert_identical(&b, &round_trip(&b));

    // Not in pre-order: written in pre-order with the motion columns moved along.
    let b = Bvh {
        joints: vec![
            joint("a", None, &[Channel::Xrotation], false),
            joint("b", None, &[Channel::Yrotation], false),
            joint("c", Some(0), &[Channel::Zrotation, Channel::Yposition], false),
        ],
        frame_time: 0.5,
        frames: 1,
        motion: vec![1.0, 2.0, 3.0, 4.0],
        name_encoding: NameEncoding::Utf8,
    };
    assert!(b.validate().is_err());
    let back = round_trip(&b);
    assert_eq!(back.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["a", "c", "b"]);
    assert_eq!(back.motion, [1.0, 3.0, 4.0, 2.0]);

    // An end site with channels is written as a JOINT; a bad parent makes a root.
    let b = Bvh {
        joints: vec![
            joint("a", None, &[], false),
            joint("x", Some(0), &[Channel::Xrotation], true),
            joint("y", Some(7), &[], false),
        ],
        frame_time: 0.5,
        frames: 1,
        motion: vec![9.0],
        name_encoding: NameEncoding::Utf8,
    };
    assert!(b.validate().is_err());
    let back = round_trip(&b);
    assert_eq!(back.joints[1].name, "x");
    assert!(!back.joints[1].is_end_site);
    assert_eq!(back.joints[2].parent, None);

    // Short motion: the missing rows are left out, so the text does not parse back.
    let b = Bvh {
        joints: vec![joint("a", None, &[Channel::Xrotation], false)],
        frame_time: 0.5,
        frames: 3,
        motion: vec![1.0],
        name_encoding: NameEncoding::Utf8,
    };
    assert!(b.validate().is_err());
    let text = bvh::write(&b, &WriteOptions::default());
    assert!(bvh::parse(text.as_bytes()).is_err());
    assert!(bvh::parse_with(text.as_bytes(), &ReadOptions { accept_frame_count_mismatch: true })
        .is_ok());
}

#[test]
fn validate_reports_violations() {
    let good = ok(SMALL);
    good.validate().unwrap();
    let cases: [fn(&mut Bvh); 18] = [
        |b| b.joints.clear(),
        |b| b.joints[1].name = " a".into(),
        |b| b.joints[1].name = "a\t".into(),
        |b| b.joints[1].name = "a\nb".into(),
        |b| b.joints[1].name = "a\rb".into(),
        |b| b.joints[1].name = String::new(),
        |b| b.joints[1].name = "x{".into(),
        |b| b.joints[2].name = "}".into(),
        |b| b.joints[1].parent = Some(1),
        |b| b.joints[1].channels.push(Channel::Zrotation),
        |b| b.joints[2].channels.push(Channel::Zrotation),
        |b| b.joints[1].is_end_site = true,
        |b| b.joints[0].offset[1] = f64::NAN,
        |b| b.motion.push(1.0),
        |b| b.motion[3] = f64::INFINITY,
        |b| b.frame_time = -1.0,
        |b| b.frames = usize::MAX,
        |b| b.name_encoding = NameEncoding::Latin1,
    ];
    for (i, f) in cases.iter().enumerate() {
        let mut b = good.clone();
        f(&mut b);
        assert!(matches!(b.validate(), Err(Error::InvalidArgument(_))), "case {i}");
    }
    // Fine: inner spaces and tabs, duplicates, any end-site name.
    let fine: [fn(&mut Bvh); 3] = [
        |b| b.joints[1].name = "Bip01 L\tThigh".into(),
        |b| b.joints[1].name = "Hips".into(),
        |b| b.joints[2].name = "Chest Nub".into(),
    ];
    for f in fine {
        let mut b = good.clone();
        f(&mut b);
        b.validate().unwrap();
        assert_identical(&b, &round_trip(&b));
    }
}

// ---------------------------------------------------------------------------------
// Property test: random skeletons and motion round-trip exactly
// ---------------------------------------------------------------------------------

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
        (-1_000_000i64..1_000_000).prop_map(|i| i as f64 / 1000.0),
    ]
}

/// Parent choice, name, end-site name choice, channels, end-site flag, offset.
type JointSpec = (u8, String, u8, Vec<Channel>, bool, [f64; 3]);

prop_compose! {
    fn joint_spec()(
        parent_choice in any::<u8>(),
        // Inner spaces and tabs, `é` and `ÿ` (Latin-1 or UTF-8), name-like words.
        name in "[A-Za-z0-9:._|\u{e9}\u{ff}-]([A-Za-z0-9:._| \t\u{e9}-]{0,8}[A-Za-z0-9:._|\u{e9}-])?",
        end_name in any::<u8>(),
        channels in prop::sample::subsequence(Channel::ALL.to_vec(), 0..=6).prop_shuffle(),
        end_site in prop::bool::weighted(0.3),
        offset in [finite(), finite(), finite()],
    ) -> JointSpec {
        (parent_choice, name, end_name, channels, end_site, offset)
    }
}

/// Joints in depth-first pre-order: each new joint hangs under the previous joint or
/// one of its ancestors, or starts a new root. End sites are named like a plain
/// `End Site` (`<parent>_end`, possibly a duplicate), like a later one
/// (`<parent>_end_2`), or freely (possibly the name of another joint).
fn build_joints(specs: Vec<JointSpec>) -> Vec<Joint> {
    let mut joints: Vec<Joint> = Vec::new();
    let mut path: Vec<usize> = Vec::new();
    for (i, (choice, name, end_name, channels, end_site, offset)) in specs.into_iter().enumerate() {
        let k = choice as usize % (path.len() + 1);
        let parent = if k == 0 || i == 0 {
            path.clear();
            None
        } else {
            path.truncate(k);
            Some(path[k - 1])
        };
        let is_end_site = end_site && parent.is_some();
        let (name, channels) = match parent {
            Some(p) if is_end_site => {
                let name = match end_name % 4 {
                    0 | 1 => format!("{}_end", joints[p].name),
                    2 => format!("{}_end_2", joints[p].name),
                    _ if end_name % 8 == 3 => joints[end_name as usize % joints.len()].name.clone(),
                    _ => name,
                };
                (name, Vec::new())
            }
            _ => (name, channels),
        };
        joints.push(Joint { name, parent, offset, channels, is_end_site });
        if !is_end_site {
            path.push(i);
        }
    }
    joints
}

fn arb_bvh() -> impl Strategy<Value = Bvh> {
    (
        prop::collection::vec(joint_spec(), 1..12),
        0usize..5,
        finite().prop_map(f64::abs),
        any::<bool>(),
    )
        .prop_flat_map(|(specs, frames, frame_time, latin1)| {
            let joints = build_joints(specs);
            let nch: usize = joints.iter().map(|j| j.channels.len()).sum();
            prop::collection::vec(finite(), frames * nch).prop_map(move |motion| {
                let mut b = Bvh {
                    joints: joints.clone(),
                    frame_time,
                    frames,
                    motion,
                    name_encoding: NameEncoding::Latin1,
                };
                // Latin-1 where the names allow it (an `é` or `ÿ` somewhere).
                if !latin1 || b.written_name_encoding() != NameEncoding::Latin1 {
                    b.name_encoding = NameEncoding::Utf8;
                }
                b
            })
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn write_then_parse_is_identity(b in arb_bvh()) {
        prop_assert!(b.validate().is_ok(), "{:?}", b.validate());
        let bytes = bvh::write_bytes(&b, &WriteOptions::default());
        let back = bvh::parse(&bytes);
        prop_assert!(back.is_ok(), "{:?}\n{}", back, String::from_utf8_lossy(&bytes));
        let back = back.unwrap();
        assert_identical(&b, &back);
        // Writing the result again gives the same bytes.
        prop_assert_eq!(&bvh::write_bytes(&back, &WriteOptions::default()), &bytes);
        // The text form has the same names (as UTF-8).
        let text = bvh::parse(bvh::write(&b, &WriteOptions::default()).as_bytes()).unwrap();
        prop_assert!(text.joints.iter().zip(&b.joints).all(|(x, y)| x.name == y.name));

        let bytes = bvh::write_bytes(&b, &WriteOptions { decimals: Some(4) });
        let back = bvh::parse(&bytes).unwrap();
        prop_assert_eq!(back.joints.len(), b.joints.len());
        for (x, y) in b.motion.iter().zip(&back.motion) {
            prop_assert!((x - y).abs() <= 0.5e-4 + x.abs() * 1e-15, "{} vs {}", x, y);
        }
    }

    #[test]
    fn written_text_survives_line_end_changes(b in arb_bvh()) {
        let bytes = bvh::write_bytes(&b, &WriteOptions::default());
        for eol in [&b"\r\n"[..], b"\r", b" \t\n\n"] {
            let changed: Vec<u8> = bytes
                .iter()
                .flat_map(|&c| if c == b'\n' { eol.to_vec() } else { vec![c] })
                .collect();
            let back = bvh::parse(&changed).unwrap();
            assert_identical(&b, &back);
        }
    }
}

// ---------------------------------------------------------------------------------
// Throughput (run with `cargo test --release --test bvh -- --ignored --nocapture`)
// ---------------------------------------------------------------------------------

#[test]
#[ignore]
fn motion_throughput() {
    let clip = bvh::parse(&data("deep-motion-editing_example.bvh")).unwrap();
    let mut big = clip.clone();
    let copies = 200;
    big.frames = clip.frames * copies;
    big.motion = clip.motion.iter().copied().cycle().take(clip.motion.len() * copies).collect();
    let text = bvh::write(&big, &WriteOptions { decimals: Some(4) });
    let rate = |what: &str, bytes: usize, start: Instant| {
        let (mb, secs) = (bytes as f64 / 1e6, start.elapsed().as_secs_f64());
        println!("{what}: {mb:.1} MB in {secs:.3} s = {:.0} MB/s", mb / secs);
    };
    let start = Instant::now();
    let parsed = bvh::parse(text.as_bytes()).unwrap();
    rate("parse", text.len(), start);
    assert_eq!(parsed.frames, big.frames);
    let start = Instant::now();
    let out = bvh::write(&parsed, &WriteOptions::default());
    rate("write", out.len(), start);
    let start = Instant::now();
    let (rot, _) = parsed.local_pose();
    println!("local_pose: {} rotations in {:.3} s", rot.len(), start.elapsed().as_secs_f64());
}
