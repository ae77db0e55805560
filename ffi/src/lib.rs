//! C ABI for meniscus (filled in by the FFI issue). For now it exports the version.

/// The library version as a NUL-terminated string.
#[unsafe(no_mangle)]
pub extern "C" fn meniscus_version() -> *const core::ffi::c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}
