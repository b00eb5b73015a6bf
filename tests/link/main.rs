//! The clinical link (docs/link.md): the OpenIGTLink codec against pyigtl's bytes and a fuzzer,
//! and the linked loop on loopback against the `rig` simulator, scripted peers, a pyigtl peer
//! and a peer built on the OpenIGTLink C++ reference library. One test binary for all of it.

mod clean_stop;
mod cli;
mod igtl_fuzz_decoder;
mod igtl_interop_pyigtl;
mod igtl_proptest_codec;
mod latency;
mod loopback;
mod peers;
#[path = "../support/process.rs"]
mod process;
mod replay;
mod support;
