//! The whole pipeline on arbitrary bytes: sniff and read, repair, partition (both metrics),
//! meshing, validation. Byte 0 picks k, byte 1 the options; the rest is the file. See
//! `vsamesh_fuzz::check_pipeline`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    vsamesh_fuzz::check_pipeline(data);
});
