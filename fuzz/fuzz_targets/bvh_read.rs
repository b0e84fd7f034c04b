//! The BVH reader on arbitrary bytes: it returns (never panics or hangs), whatever it
//! accepts passes `Bvh::validate`, reads back identically after writing, and gives
//! a local pose of the right size.
#![no_main]

use kinemath::bvh::{self, ReadOptions, WriteOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let strict = bvh::parse(data);
    let lenient = bvh::parse_with(
        data,
        &ReadOptions {
            accept_frame_count_mismatch: true,
        },
    );
    if let Ok(b) = &strict {
        // A file that is fine strictly is read the same way leniently.
        assert_eq!(lenient.as_ref().ok(), Some(b));
    }
    if let Ok(b) = &lenient {
        b.validate().expect("a parsed file validates");
        assert_eq!(b.motion.len(), b.frames * b.num_channels());
        let again = bvh::parse(bvh::write(b, &WriteOptions::default()).as_bytes())
            .expect("written file reads back");
        assert_eq!(&again, b);
        let (rotations, translations) = b.local_pose();
        assert_eq!(rotations.len(), b.frames * b.joints.len());
        assert_eq!(translations.len(), b.frames * b.joints.len());
    }
});
