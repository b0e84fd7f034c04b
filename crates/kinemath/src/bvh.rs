//! BVH motion files: reader and writer.
