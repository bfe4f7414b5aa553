//! The hostile-input corpus: malformed and adversarial glTF/GLB files made in code.
//!
//! Every [`Case`] is a set of files (the first one is opened), what `satrender` must do
//! with it ([`Expect`]) and the words its message must contain. The harness in
//! `tests/hostile_inputs.rs` runs each through the binary; `fuzz/` seeds its load
//! target from the same cases. Groups, one file each: [`container`] (GLB framing and
//! JSON), [`buffers`] (buffers, views, accessors, indices), [`geometry`] (coordinates
//! and triangles), [`images`] (textures and decompression bombs), [`structure`]
//! (extensions, node graphs, URIs, sheer size).
#![allow(dead_code)] // each test binary uses a different part of the corpus

pub mod buffers;
pub mod container;
pub mod geometry;
pub mod gltf;
pub mod images;
pub mod png;
pub mod runner;
pub mod structure;

use std::sync::OnceLock;
use std::time::Duration;

/// What `satrender` must do with a case.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Expect {
    /// Refuse: non-zero exit, the message names the file and the problem, no image.
    Error,
    /// Render anyway: exit 0, an image, and a warning naming the problem.
    Warning,
    /// Valid if unusual: exit 0 and an image; no particular message required.
    Clean,
    /// Breaks a spec "MUST" that is harmless to render: either refused like
    /// [`Expect::Error`] (message with the words) or rendered (exit 0, an image).
    Tolerated,
    /// Either refused like [`Expect::Error`] or rendered with a warning like
    /// [`Expect::Warning`]; both messages must contain the words.
    ErrorOrWarning,
}

/// One hostile input.
#[derive(Clone, Debug)]
pub struct Case {
    /// Identifier (also the test name).
    pub name: &'static str,
    /// What is wrong with the input, for reports.
    pub about: &'static str,
    /// Files to write into an empty directory; `files[0]` is the one opened.
    pub files: Vec<(String, Vec<u8>)>,
    /// The required behaviour.
    pub expect: Expect,
    /// Each entry must occur in stderr (case-insensitive); `a|b` accepts either.
    pub words: Vec<&'static str>,
    /// Further names that must occur in stderr besides the opened file (an image, a
    /// buffer, an extension).
    pub names: Vec<String>,
    /// Whether `info` (load only) must behave the same as `render`; false when the
    /// problem only shows once rendering starts.
    pub info_too: bool,
    /// Wall-clock bound for one run.
    pub timeout: Duration,
    /// Whether to render with every intersection backend (geometry cases), not only
    /// the default one.
    pub all_backends: bool,
}

impl Case {
    fn new(name: &'static str, about: &'static str, files: Vec<(String, Vec<u8>)>) -> Self {
        Case {
            name,
            about,
            files,
            expect: Expect::Error,
            words: Vec::new(),
            names: Vec::new(),
            info_too: true,
            timeout: Duration::from_secs(60),
            all_backends: false,
        }
    }

    /// A case that must be refused with a message containing `words`.
    pub fn error(
        name: &'static str,
        about: &'static str,
        files: Vec<(String, Vec<u8>)>,
        words: &[&'static str],
    ) -> Self {
        Case { words: words.to_vec(), ..Case::new(name, about, files) }
    }

    /// A renderable case whose warning must contain `words`.
    pub fn warning(
        name: &'static str,
        about: &'static str,
        files: Vec<(String, Vec<u8>)>,
        words: &[&'static str],
    ) -> Self {
        Case { expect: Expect::Warning, words: words.to_vec(), ..Case::new(name, about, files) }
    }

    /// A valid, renderable case.
    pub fn clean(name: &'static str, about: &'static str, files: Vec<(String, Vec<u8>)>) -> Self {
        Case { expect: Expect::Clean, ..Case::new(name, about, files) }
    }

    /// The file breaks a rule that a lenient loader may ignore (see [`Expect::Tolerated`]).
    pub fn tolerated(mut self) -> Self {
        self.expect = Expect::Tolerated;
        self
    }

    /// Tolerated, and a refusal must contain `words`.
    pub fn tolerating(mut self, words: &[&'static str]) -> Self {
        self.words = words.to_vec();
        self.expect = Expect::Tolerated;
        self
    }

    /// Either an error or a warning is right (see [`Expect::ErrorOrWarning`]).
    pub fn error_or_warning(mut self) -> Self {
        self.expect = Expect::ErrorOrWarning;
        self
    }

    /// Requires `name` in the message too.
    pub fn naming(mut self, name: impl Into<String>) -> Self {
        self.names.push(name.into());
        self
    }

    /// Sets the time bound.
    pub fn within(mut self, seconds: u64) -> Self {
        self.timeout = Duration::from_secs(seconds);
        self
    }

    /// The problem shows only when rendering (so `info` may succeed).
    pub fn render_only(mut self) -> Self {
        self.info_too = false;
        self
    }

    /// Renders with every backend.
    pub fn on_every_backend(mut self) -> Self {
        self.all_backends = true;
        self
    }

    /// The name of the file that is opened.
    pub fn main_file(&self) -> &str {
        &self.files[0].0
    }

    /// Total bytes of the case's files.
    pub fn size(&self) -> usize {
        self.files.iter().map(|(_, b)| b.len()).sum()
    }
}

/// Every case of the corpus, in a stable order.
pub fn all() -> Vec<Case> {
    let mut cases = Vec::new();
    cases.extend(container::cases());
    cases.extend(buffers::cases());
    cases.extend(geometry::cases().into_iter().map(Case::on_every_backend));
    cases.extend(images::cases());
    cases.extend(structure::cases());
    cases
}

/// The whole corpus, built once per test binary.
pub fn cached() -> &'static [Case] {
    static CORPUS: OnceLock<Vec<Case>> = OnceLock::new();
    CORPUS.get_or_init(all)
}

/// The case called `name`.
pub fn by_name(name: &str) -> &'static Case {
    match cached().iter().find(|c| c.name == name) {
        Some(c) => c,
        None => panic!("no corpus case named {name}"),
    }
}

/// A single-file case list entry.
pub fn one(name: impl Into<String>, bytes: Vec<u8>) -> Vec<(String, Vec<u8>)> {
    vec![(name.into(), bytes)]
}
