//! The ply reader on arbitrary bytes: never panics, and whatever loads is a consistent mesh.
#![no_main]

use libfuzzer_sys::fuzz_target;
use vsamesh::mesh::io::Format;

fuzz_target!(|data: &[u8]| {
    vsamesh_fuzz::check_parser(data, Some(Format::Ply));
});
