//! Finds Embree (3 or 4) and binds the header it found with bindgen.
//!
//! Only active with the `embree` cargo feature. The bindings are generated from the
//! installed header, never vendored: struct layouts differ between Embree releases and
//! build options (Embree 4.3 built with instance arrays has a 96-byte `RTCRayHit`, 4.2
//! headers say 80), and a layout that disagrees with the library is memory corruption.
//!
//! Search order: `$EMBREE_DIR/include` (library in `$EMBREE_DIR/lib`, linked with an
//! rpath), then the system include paths; in each place `embree4/rtcore.h` is preferred
//! over `embree3/rtcore.h`.

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    // Without the `embree` feature there is nothing to find, bind or link (and bindgen,
    // an optional build dependency, is not even compiled).
    #[cfg(feature = "embree")]
    if std::env::var_os("CARGO_FEATURE_EMBREE").is_some() {
        embree::run();
    }
}

#[cfg(feature = "embree")]
mod embree {
    pub fn run() {
        println!("cargo::rerun-if-env-changed=EMBREE_DIR");
        println!("cargo::rerun-if-env-changed=DOCS_RS");
        println!("cargo::rerun-if-env-changed=CPATH");
        println!("cargo::rerun-if-env-changed=C_INCLUDE_PATH");
        println!("cargo::rustc-check-cfg=cfg(embree_v3)");
        println!("cargo::rustc-check-cfg=cfg(embree_v4)");

        let mut tried = Vec::new();
        let found = match find_embree(&mut tried) {
            Some(found) => found,
            None => fail(&not_found_message(&tried)),
        };
        let header = found.include_dir.join(format!("embree{}", found.major)).join("rtcore.h");
        println!("cargo::rerun-if-changed={}", header.display());
        println!("cargo::rustc-cfg=embree_v{}", found.major);

        generate_bindings(&found, &header);

        if env::var_os("DOCS_RS").is_some() {
            // docs.rs builds documentation only and has no Embree library to link.
            return;
        }
        // Before the Embree link line: the static archive's Embree calls must resolve
        // against a library named after it.
        compile_c_baseline(&found);
        if let Some(lib_dir) = &found.lib_dir {
            println!("cargo::rustc-link-search=native={}", lib_dir.display());
            if found.rpath {
                // Tests, examples and the binary must find the library at run time without
                // LD_LIBRARY_PATH (EMBREE_DIR is usually a private cache folder).
                println!("cargo::rustc-link-arg=-Wl,-rpath,{}", lib_dir.display());
            }
        }
        println!("cargo::rustc-link-lib=dylib=embree{}", found.major);
    }
    use std::env;
    use std::path::{Path, PathBuf};

    /// An Embree installation: which API major version, where its headers and library are.
    struct Found {
        major: u32,
        /// Directory containing `embree{major}/rtcore.h`.
        include_dir: PathBuf,
        /// Directory to add to the link search path (None: the linker's default paths).
        lib_dir: Option<PathBuf>,
        /// Whether `lib_dir` needs an rpath (not on the loader's default path).
        rpath: bool,
    }

    /// Looks in `EMBREE_DIR`, then the system include paths; records every place tried.
    fn find_embree(tried: &mut Vec<String>) -> Option<Found> {
        if let Some(dir) = env::var_os("EMBREE_DIR") {
            let dir = PathBuf::from(dir);
            let include_dir = dir.join("include");
            let lib_dir = dir.join("lib");
            for major in [4, 3] {
                let header = include_dir.join(format!("embree{major}/rtcore.h"));
                tried.push(format!("{} (EMBREE_DIR)", header.display()));
                if !header.is_file() {
                    continue;
                }
                if !has_library(&lib_dir, major) {
                    tried.push(format!(
                        "{}/libembree{major}.so (EMBREE_DIR: header found but no library)",
                        lib_dir.display()
                    ));
                    // EMBREE_DIR was given explicitly: do not silently fall back to another
                    // installation whose ABI may differ.
                    return None;
                }
                return Some(Found { major, include_dir, lib_dir: Some(lib_dir), rpath: true });
            }
            return None;
        }

        let dirs = system_include_dirs();
        for major in [4, 3] {
            for include_dir in &dirs {
                let header = include_dir.join(format!("embree{major}/rtcore.h"));
                tried.push(header.display().to_string());
                if header.is_file() {
                    // A prefix like /usr/local/include has its library in /usr/local/lib,
                    // which the linker does not search by default; /usr/include does not
                    // need a search path (the multiarch lib dirs are the default).
                    let lib_dir = include_dir
                        .parent()
                        .map(|p| p.join("lib"))
                        .filter(|l| include_dir != Path::new("/usr/include") && l.is_dir());
                    return Some(Found {
                        major,
                        include_dir: include_dir.clone(),
                        lib_dir,
                        rpath: false,
                    });
                }
            }
        }
        None
    }

    /// Include directories a C compiler searches by default, plus `CPATH`/`C_INCLUDE_PATH`.
    fn system_include_dirs() -> Vec<PathBuf> {
        let mut dirs = Vec::new();
        for var in ["CPATH", "C_INCLUDE_PATH"] {
            if let Some(v) = env::var_os(var) {
                dirs.extend(env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()));
            }
        }
        for d in ["/usr/local/include", "/usr/include", "/opt/homebrew/include"] {
            dirs.push(PathBuf::from(d));
        }
        dirs
    }

    fn has_library(lib_dir: &Path, major: u32) -> bool {
        ["so", "dylib", "lib"]
            .iter()
            .any(|ext| lib_dir.join(format!("libembree{major}.{ext}")).exists())
            || lib_dir.join(format!("embree{major}.lib")).exists()
    }

    /// Compiles the raw-C Embree baseline of `satrender bench` (benches/embree_c) against
    /// the header that was found, so it measures the same library the wrapper uses.
    fn compile_c_baseline(found: &Found) {
        let source = "benches/embree_c/trace16.c";
        println!("cargo::rerun-if-changed={source}");
        cc::Build::new()
            .file(source)
            .include(&found.include_dir)
            .define("SATR_EMBREE_MAJOR", found.major.to_string().as_str())
            .opt_level(3)
            .warnings(true)
            .compile("satrender_embree_c");
    }

    /// Runs bindgen on `header`, writing `$OUT_DIR/embree_bindings.rs`.
    fn generate_bindings(found: &Found, header: &Path) {
        let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"))
            .join("embree_bindings.rs");
        let builder = bindgen::Builder::default()
            .header(header.display().to_string())
            .clang_arg(format!("-I{}", found.include_dir.display()))
            .allowlist_function("rtc.*")
            .allowlist_type("RTC.*")
            .allowlist_var("RTC.*")
            // C enums become integer constants: Embree ORs flag enums together, and a
            // Rust enum holding an undeclared value would be undefined behaviour.
            .default_enum_style(bindgen::EnumVariation::Consts)
            .prepend_enum_name(false)
            .derive_default(true)
            .derive_debug(true)
            .layout_tests(true)
            .generate_comments(false)
            .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
        // libclang missing makes bindgen panic; turn that into the same clear message.
        let result =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || builder.generate()));
        let bindings = match result {
            Ok(Ok(b)) => b,
            Ok(Err(e)) => fail(&format!(
                "bindgen failed on {}: {e}\n  (is libclang installed? apt-get install libclang-dev)",
                header.display()
            )),
            Err(_) => fail(&format!(
                "bindgen could not run on {} (libclang not found?).\n  Install it with: \
                 apt-get install libclang-dev   (or set LIBCLANG_PATH)\n  Or build without \
                 Embree: cargo build --no-default-features",
                header.display()
            )),
        };
        if let Err(e) = bindings.write_to_file(&out) {
            fail(&format!("cannot write {}: {e}", out.display()));
        }
    }

    fn not_found_message(tried: &[String]) -> String {
        let mut msg = String::from(
            "Embree not found (the default feature `embree` needs Embree 3 or 4 headers and library).\n  Tried:\n",
        );
        for t in tried {
            msg.push_str("    ");
            msg.push_str(t);
            msg.push('\n');
        }
        msg.push_str(
            "  Fix one of:\n    apt-get install libembree-dev libclang-dev     \
             (Debian/Ubuntu: Embree 3 on Debian 12, Embree 4 on Debian 13)\n    \
             EMBREE_DIR=/path/to/embree cargo build     (expects include/embree{3,4}/rtcore.h \
             and lib/libembree{3,4}.so; scripts/embree4.sh assembles Embree 4)\n    \
             cargo build --no-default-features          (pure-Rust BVH only, no Embree)",
        );
        msg
    }

    /// Stops the build with one readable message (cargo shows a build script's stderr).
    fn fail(msg: &str) -> ! {
        eprintln!("\nerror: {msg}\n");
        std::process::exit(1);
    }
}
