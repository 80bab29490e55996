//! Finds Debian's system Ipopt through pkg-config, generates bindings to its C interface with
//! bindgen, and links `libipopt`. Nothing is downloaded or compiled here.

use std::env;
use std::path::PathBuf;

const PACKAGES_HINT: &str = "effopt needs Debian's Ipopt, pkg-config and libclang to build.\n\
     Install them with:\n\n    sudo apt-get install coinor-libipopt-dev libclang-dev pkg-config\n\n\
     (or run scripts/setup, which installs only what is missing)";

fn fail(what: &str) -> ! {
    // A build script reports through stderr; one message that names the packages.
    eprintln!("\nerror: {what}\n\n{PACKAGES_HINT}\n");
    std::process::exit(1);
}

fn main() {
    println!("cargo:rerun-if-changed=ffi/ipopt.h");
    println!("cargo:rerun-if-changed=build.rs");

    // Probe without letting pkg-config emit its link lines: Debian's ipopt.pc lists lapack,
    // blas and MUMPS, whose unversioned .so links are absent without their -dev packages.
    // libipopt.so carries its own dependencies, so linking it alone is enough.
    let lib = match pkg_config::Config::new()
        .cargo_metadata(false)
        .atleast_version("3.11")
        .probe("ipopt")
    {
        Ok(lib) => lib,
        Err(e) => fail(&format!("could not find Ipopt through pkg-config ({e})")),
    };
    // `effopt --version` names the Ipopt it was built against (Ipopt 3.11's C interface has
    // no version query to ask at run time).
    println!("cargo:rustc-env=EFFOPT_IPOPT_VERSION={}", lib.version);
    for path in &lib.link_paths {
        println!("cargo:rustc-link-search=native={}", path.display());
    }
    println!("cargo:rustc-link-lib=dylib=ipopt");

    let mut builder = bindgen::Builder::default()
        .header("ffi/ipopt.h")
        .allowlist_function("CreateIpoptProblem")
        .allowlist_function("FreeIpoptProblem")
        .allowlist_function("AddIpopt.*Option")
        .allowlist_function("OpenIpoptOutputFile")
        .allowlist_function("SetIpoptProblemScaling")
        .allowlist_function("SetIntermediateCallback")
        .allowlist_function("IpoptSolve")
        .allowlist_type("ApplicationReturnStatus")
        .allowlist_type("AlgorithmMode")
        // A newtype, so that a return code outside the enum is not undefined behaviour.
        .newtype_enum("ApplicationReturnStatus")
        .newtype_enum("AlgorithmMode")
        .layout_tests(false)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
    for path in &lib.include_paths {
        builder = builder.clang_arg(format!("-I{}", path.display()));
    }
    for (k, v) in &lib.defines {
        builder = builder.clang_arg(match v {
            Some(v) => format!("-D{k}={v}"),
            None => format!("-D{k}"),
        });
    }
    let bindings =
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| builder.generate())) {
            Ok(Ok(b)) => b,
            Ok(Err(e)) => fail(&format!("bindgen could not read Ipopt's C interface ({e})")),
            Err(_) => fail("bindgen could not load libclang"),
        };
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Err(e) = bindings.write_to_file(out.join("ipopt_bindings.rs")) {
        fail(&format!("could not write the Ipopt bindings ({e})"));
    }
}
