//! Every case of the hostile-input corpus (`tests/corpus/`) through the real binary:
//! `satrender render CASE -o out/out.exr` and `satrender info CASE`, each as a
//! subprocess under a memory limit and a time bound.
//!
//! For every run: no "panicked", no signal (abort, segfault, stack overflow, OOM
//! kill), no timeout, no flood of messages. Then, by the case's [`Expect`]:
//! refusals exit non-zero, name the file and the problem and leave no file in the
//! output directory; renderable cases exit 0 with exactly `out.exr` written (and, for
//! warnings, a message naming the file and the problem).
//!
//! Cases that reveal a bug in another module are marked `#[ignore = "FINDING: ..."]`
//! below with the symptom, so `cargo test -- --ignored` replays them.

mod corpus;

use corpus::runner::{listing, satrender_in, Outcome};
use corpus::{Case, Expect};
use std::path::Path;

/// Longest acceptable stderr: warnings about a million primitives must be summarised.
const MAX_STDERR: usize = 64 * 1024;
const WIDTH: &str = "32";
const HEIGHT: &str = "24";

fn write_case(case: &Case, dir: &Path) {
    for (name, bytes) in &case.files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).unwrap_or_else(|e| panic!("mkdir {parent:?}: {e}"));
        }
        std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("write {path:?}: {e}"));
    }
}

/// Case-insensitive check that every word group (alternatives split by `|`) occurs.
fn missing_words(text: &str, words: &[&str]) -> Vec<String> {
    let lower = text.to_lowercase();
    words
        .iter()
        .filter(|group| !group.split('|').any(|w| lower.contains(&w.to_lowercase())))
        .map(|g| g.to_string())
        .collect()
}

/// Checks that hold for every run of every case.
fn check_sane(case: &Case, run: &Outcome, problems: &mut Vec<String>) {
    if run.timed_out {
        problems.push(format!("did not finish within {:?}", case.timeout));
    } else if let Some(sig) = run.signal {
        problems.push(format!("killed by signal {sig} (crash, abort or out of memory)"));
    }
    if run.stderr.contains("panicked") || run.stdout.contains("panicked") {
        problems.push("panicked".into());
    }
    if run.stderr.contains("overflowed its stack") {
        problems.push("stack overflow".into());
    }
    if run.stderr.contains("memory allocation") {
        problems.push("ran out of memory".into());
    }
    // clap's usage errors (exit 2) echo the arguments, file name included: they must
    // not pass for a message about the file.
    if run.code == Some(2) && run.stderr.contains("Usage:") {
        problems.push("command-line usage error, not a verdict on the file".into());
    }
    if run.stderr.len() > MAX_STDERR {
        problems.push(format!("{} bytes of stderr (flood of messages)", run.stderr.len()));
    }
}

/// The message must name the file, the case's other names, and the problem.
fn check_message(case: &Case, text: &str, kind: &str, problems: &mut Vec<String>) {
    if !text.contains(case.main_file()) {
        problems.push(format!("{kind} does not name the file {}", case.main_file()));
    }
    for n in &case.names {
        if !text.contains(n.as_str()) {
            problems.push(format!("{kind} does not name {n}"));
        }
    }
    let missing = missing_words(text, &case.words);
    if !missing.is_empty() {
        problems.push(format!("{kind} lacks any of the words {missing:?}"));
    }
}

/// What the run should have been judged as, given the case and its exit code.
fn judged_as(case: &Case, run: &Outcome) -> Expect {
    match case.expect {
        Expect::Tolerated if run.success() => Expect::Clean,
        Expect::Tolerated => Expect::Error,
        Expect::ErrorOrWarning if run.success() => Expect::Warning,
        Expect::ErrorOrWarning => Expect::Error,
        e => e,
    }
}

/// The backends a case is rendered with: every compiled-in backend for geometry
/// cases (Embree must never see what the BVH survives, and the other way round), the
/// build's default otherwise. `SATRENDER_TEST_BACKEND=name` forces one.
fn backends(case: &Case) -> Vec<Option<String>> {
    if let Some(b) = corpus::runner::forced_backend() {
        return vec![Some(b)];
    }
    if !case.all_backends {
        return vec![None];
    }
    let mut v = vec![Some("bvh".to_string())];
    if cfg!(feature = "embree") {
        v.insert(0, Some("embree".to_string()));
    }
    v
}

fn check_render(case: &Case, dir: &Path, problems: &mut Vec<String>) -> Outcome {
    let mut last = None;
    for backend in backends(case) {
        let out_dir = dir.join("out");
        let _ = std::fs::remove_dir_all(&out_dir);
        std::fs::create_dir_all(&out_dir).unwrap_or_else(|e| panic!("mkdir {out_dir:?}: {e}"));
        let mut args = vec![
            "render",
            case.main_file(),
            "-o",
            "out/out.exr",
            "--width",
            WIDTH,
            "--height",
            HEIGHT,
        ];
        if let Some(b) = &backend {
            args.extend(["--backend", b.as_str()]);
        }
        let run = satrender_in(dir, &args, case.timeout);
        let mut p = Vec::new();
        check_sane(case, &run, &mut p);
        let left = listing(&out_dir);
        match judged_as(case, &run) {
            Expect::Error => {
                if run.success() {
                    p.push("exit code 0, expected a refusal".into());
                }
                check_message(case, &run.stderr, "error", &mut p);
                if !left.is_empty() {
                    p.push(format!("files left in the output directory: {left:?}"));
                }
            }
            expect => {
                if !run.success() {
                    p.push(format!("exit code {:?}, expected 0 (renderable)", run.code));
                }
                if expect == Expect::Warning {
                    check_message(case, &run.stderr, "warning", &mut p);
                }
                if left != ["out.exr"] {
                    p.push(format!("output directory holds {left:?}, expected [\"out.exr\"]"));
                }
            }
        }
        let label = backend.as_deref().unwrap_or("default backend");
        problems.extend(p.into_iter().map(|m| format!("render ({label}): {m}")));
        if !problems.is_empty() {
            return run;
        }
        last = Some(run);
    }
    last.unwrap_or_else(|| panic!("no backend to render with"))
}

fn check_info(case: &Case, dir: &Path, problems: &mut Vec<String>) -> Outcome {
    let run = satrender_in(dir, &["info", case.main_file()], case.timeout);
    let mut p = Vec::new();
    check_sane(case, &run, &mut p);
    let both = format!("{}\n{}", run.stderr, run.stdout);
    match judged_as(case, &run) {
        Expect::Error => {
            if case.info_too && run.success() {
                p.push("exit code 0, expected a refusal".into());
            }
            if !run.success() {
                check_message(case, &run.stderr, "error", &mut p);
            }
        }
        Expect::Warning => {
            if !run.success() {
                p.push(format!("exit code {:?}, expected 0 (loadable)", run.code));
            }
            check_message(case, &both, "warning", &mut p);
        }
        _ => {
            if !run.success() {
                p.push(format!("exit code {:?}, expected 0 (loadable)", run.code));
            }
        }
    }
    problems.extend(p.into_iter().map(|m| format!("info: {m}")));
    run
}

/// Runs one case through `render` and `info` and fails with every problem found.
fn check(case: &Case) {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("tempdir: {e}"));
    write_case(case, dir.path());
    let mut problems = Vec::new();
    let render = check_render(case, dir.path(), &mut problems);
    let info = check_info(case, dir.path(), &mut problems);
    if !problems.is_empty() {
        panic!(
            "case {} ({}; expected {:?}):\n  - {}\n\n== render ==\n{}\n\n== info ==\n{}",
            case.name,
            case.about,
            case.expect,
            problems.join("\n  - "),
            render.describe(),
            info.describe()
        );
    }
}

/// One `#[test]` per corpus case, so each shows up (and can be ignored) by name.
macro_rules! corpus_tests {
    ($($(#[$attr:meta])* $name:ident),* $(,)?) => {
        $(
            $(#[$attr])*
            #[test]
            fn $name() {
                check(corpus::by_name(stringify!($name)));
            }
        )*
        /// Every case that has a test above.
        const TESTED: &[&str] = &[$(stringify!($name)),*];
    };
}

corpus_tests! {
    // container
    baseline_glb,
    baseline_gltf,
    empty_file,
    header_only_8_bytes,
    wrong_magic,
    glb_version_1,
    glb_version_3,
    header_length_past_end,
    json_chunk_length_past_end,
    json_chunk_length_4gib,
    bin_chunk_length_past_end,
    bin_chunk_shorter_than_buffer,
    first_chunk_is_bin,
    glb_missing_bin_chunk,
    glb_truncated_in_bin,
    glb_truncated_in_json,
    glb_json_not_utf8,
    bad_json_unterminated,
    bad_json_trailing_garbage,
    json_top_level_array,
    json_missing_asset,
    asset_version_1,
    json_wrong_types,
    json_nested_100k,
    json_duplicate_keys_and_nulls,
    // buffers
    missing_bin_file,
    bin_file_shorter_than_byte_length,
    buffer_byte_length_absurd,
    buffer_view_past_buffer,
    accessor_offset_past_view,
    accessor_count_past_view,
    accessor_count_2_pow_31,
    stride_smaller_than_element,
    stride_not_multiple_of_4,
    stride_past_view,
    accessor_offset_misaligned,
    accessor_index_missing,
    buffer_view_index_missing,
    position_wrong_component_type,
    position_wrong_type,
    float_indices,
    index_past_vertex_count,
    index_u32_max,
    sparse_indices_past_count,
    sparse_values_short,
    data_uri_bad_base64,
    buffer_uri_http,
    // geometry
    nan_position,
    inf_position,
    all_positions_nan,
    huge_coordinates,
    max_float_coordinates,
    subnormal_triangle,
    zero_area_triangles,
    only_degenerate_triangles,
    duplicate_triangles,
    non_indexed_count_not_multiple_of_3,
    invalid_primitive_mode,
    strip_and_fan_too_short,
    zero_scale_node,
    transform_overflows_to_inf,
    singular_matrix,
    texcoords_nan,
    texcoords_huge,
    texcoords_degenerate,
    normals_zero_and_nan,
    absurd_material_factors,
    camera_zero_fov,
    light_degenerate_spot,
    // images
    missing_image,
    empty_image,
    corrupt_png,
    truncated_png,
    png_bad_crc,
    text_named_png,
    jpeg_named_png,
    ktx2_image_uri,
    ktx2_image_mime,
    png_bomb_100000,
    png_bomb_wide,
    png_bomb_embedded,
    png_bomb_data_uri,
    jpeg_bomb,
    png_zero_width,
    png_bad_bit_depth,
    image_view_past_buffer,
    image_data_uri_bad_base64,
    texture_source_missing,
    material_texture_missing,
    texcoord_set_missing,
    grey16_png,
    image_uri_non_utf8_escape,
    image_both_uri_and_view,
    // structure
    required_extension_unknown,
    required_draco,
    required_basisu,
    required_not_a_string,
    node_cycle,
    node_self_child,
    node_cycle_unreachable_root,
    node_two_parents,
    instancing_bomb_2_pow_40,
    deep_chain_100k,
    scene_root_missing,
    default_scene_missing,
    node_mesh_missing,
    node_camera_missing,
    no_geometry,
    buffer_uri_non_utf8_escape,
    buffer_uri_truncated_escape,
    buffer_uri_absolute_path,
    image_uri_absolute_path,
    million_point_primitives,
    million_empty_primitives,
}

#[test]
fn every_case_has_a_test_and_the_corpus_is_large_enough() {
    let all = corpus::all();
    let names: Vec<&str> = all.iter().map(|c| c.name).collect();
    let untested: Vec<&&str> = names.iter().filter(|n| !TESTED.contains(n)).collect();
    let unknown: Vec<&&str> = TESTED.iter().filter(|n| !names.contains(n)).collect();
    assert!(untested.is_empty(), "cases without a test: {untested:?}");
    assert!(unknown.is_empty(), "tests without a case: {unknown:?}");
    let mut seen = std::collections::HashSet::new();
    for n in &names {
        assert!(seen.insert(n), "duplicate case name {n}");
    }
    assert!(all.len() >= 40, "only {} cases; the corpus needs at least 40", all.len());
    let bytes: usize = all.iter().map(Case::size).sum();
    let files: usize = all.iter().map(|c| c.files.len()).sum();
    eprintln!("corpus: {} cases, {} files, {} bytes", all.len(), files, bytes);
}

/// Writes every case's files under `$SATRENDER_CORPUS_DUMP/<case>/` (fuzzer seeds,
/// the valgrind script's scene); `SATRENDER_CORPUS_ONLY=a,b` picks cases. Ignored
/// unless asked for.
#[test]
#[ignore = "writes files; run with SATRENDER_CORPUS_DUMP=dir -- --ignored dump_corpus"]
fn dump_corpus() {
    let Some(root) = std::env::var_os("SATRENDER_CORPUS_DUMP") else {
        panic!("set SATRENDER_CORPUS_DUMP to the directory to write into");
    };
    let only = std::env::var("SATRENDER_CORPUS_ONLY").unwrap_or_default();
    let wanted = |name: &str| only.is_empty() || only.split(',').any(|n| n == name);
    for case in corpus::all().into_iter().filter(|c| wanted(c.name)) {
        let dir = Path::new(&root).join(case.name);
        write_case(&case, &dir);
    }
}
