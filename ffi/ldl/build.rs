//! Gives the shared library the SONAME `libhsl.so`: Ipopt's HSL loader calls
//! `dlopen("libhsl.so")`, and the dynamic loader matches a library already in the process by its
//! SONAME, so effopt can load this file by its path first and Ipopt then finds it.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libhsl.so");
}
