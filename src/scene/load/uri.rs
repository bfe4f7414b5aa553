//! URIs of buffers and images (glTF 2.0 spec section 3.6.1 / RFC 3986): `data:` URIs
//! decoded in memory, relative references percent-decoded and resolved against the
//! scene's directory.
//!
//! A relative reference must stay inside the scene's folder tree: `textures/a.png` and
//! `textures/../a.png` are fine, `../shared/a.png` is refused unless
//! [`super::LoadOptions::allow_outside_uris`] is set (`--allow-outside-uris`), so a
//! downloaded scene cannot read `../../../../etc/passwd` or `~/.ssh/...` as an "image".
//! The check is lexical (on the URI's path components, before the file system is
//! asked), so it does not depend on what exists; symbolic links inside the folder are
//! followed as the user placed them.
//!
//! Decoding is done here rather than by the `gltf` importer, which panics on a percent
//! escape that is not UTF-8.

use super::error::{Diag, SceneError};
use base64::Engine;
use std::path::{Path, PathBuf};

/// Where a URI's bytes are.
pub(crate) enum Resolved {
    /// Bytes embedded in a `data:` URI (images are recognised by their content, not
    /// the declared media type).
    Data {
        /// The decoded bytes.
        bytes: Vec<u8>,
    },
    /// A file on disk.
    File(PathBuf),
}

/// Where relative URIs resolve, and whether they may leave that folder.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Base<'a> {
    /// The scene file's directory.
    pub dir: &'a Path,
    /// Let `..` climb above `dir`.
    pub allow_outside: bool,
}

/// Whether `relative` climbs above its starting folder at any point (`a/../../b` does,
/// `a/../b` does not).
fn leaves_folder(relative: &Path) -> bool {
    let mut depth: i64 = 0;
    for c in relative.components() {
        match c {
            std::path::Component::ParentDir => depth -= 1,
            std::path::Component::Normal(_) => depth += 1,
            _ => {}
        }
        if depth < 0 {
            return true;
        }
    }
    false
}

/// Resolves `uri` (found at JSON path `json_path`) against `base`.
pub(crate) fn resolve(
    uri: &str,
    base: Option<Base<'_>>,
    json_path: &str,
    max_bytes: u64,
    diag: &Diag,
) -> Result<Resolved, SceneError> {
    if uri.get(..5).is_some_and(|p| p.eq_ignore_ascii_case("data:")) {
        return decode_data_uri(&uri[5..], json_path, max_bytes, diag);
    }
    if let Some(scheme) = scheme_of(uri) {
        return Err(diag.json(
            json_path,
            format!("URI '{uri}' uses the scheme '{scheme}:'; only relative paths and data: URIs are supported"),
        ));
    }
    let decoded: Vec<u8> = percent_encoding::percent_decode_str(uri).collect();
    let decoded = String::from_utf8(decoded).map_err(|_| {
        diag.json(json_path, format!("URI '{uri}' has percent escapes that do not decode to UTF-8"))
    })?;
    if decoded.contains('\0') {
        return Err(diag.json(json_path, format!("URI '{uri}' contains a NUL character")));
    }
    let relative = Path::new(&decoded);
    // glTF 2.0 (section 2.8): URIs are data: URIs or relative references. An absolute
    // path would let a downloaded scene read any file the user can (/etc/passwd as
    // an "image"), so it is refused.
    if relative.is_absolute() {
        return Err(diag.json(
            json_path,
            format!("URI '{uri}' is an absolute path; glTF resources must be relative to the scene file or data: URIs"),
        ));
    }
    match base {
        Some(b) if !b.allow_outside && leaves_folder(relative) => Err(diag.json(
            json_path,
            format!(
                "URI '{uri}' leads outside the scene's folder '{}'; pass --allow-outside-uris \
                 (LoadOptions::allow_outside_uris) if the scene may read files there",
                b.dir.display()
            ),
        )),
        Some(b) => Ok(Resolved::File(b.dir.join(relative))),
        None => Err(diag.json(
            json_path,
            format!("URI '{uri}' is a relative path, but the scene was loaded from memory without a base directory"),
        )),
    }
}

/// The URI scheme, if `uri` has one (`scheme ":"` with scheme = ALPHA *( ALPHA / DIGIT
/// / "+" / "-" / "." )). A single letter is treated as a Windows drive, not a scheme.
fn scheme_of(uri: &str) -> Option<&str> {
    let colon = uri.find(':')?;
    let scheme = &uri[..colon];
    let mut chars = scheme.chars();
    let first = chars.next()?;
    let valid = first.is_ascii_alphabetic()
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'));
    (valid && scheme.len() > 1).then_some(scheme)
}

/// Decodes the part of a `data:` URI after `data:` (RFC 2397).
fn decode_data_uri(
    rest: &str,
    json_path: &str,
    max_bytes: u64,
    diag: &Diag,
) -> Result<Resolved, SceneError> {
    let comma = rest
        .find(',')
        .ok_or_else(|| diag.json(json_path, "data: URI has no ',' before its data"))?;
    let (header, payload) = (&rest[..comma], &rest[comma + 1..]);
    let is_base64 = header.ends_with(";base64");
    // Base64 yields 3 bytes per 4 characters; percent-encoded data at most one per character.
    let estimate = payload.len() as u64 / 4 * 3;
    if estimate > max_bytes {
        return Err(diag.too_large(format!("the data: URI at {json_path}"), estimate, max_bytes));
    }
    let bytes = if is_base64 {
        let text: Vec<u8> = percent_encoding::percent_decode_str(payload)
            .filter(|b| !b.is_ascii_whitespace())
            .collect();
        base64_engine()
            .decode(&text)
            .map_err(|e| diag.json(json_path, format!("data: URI holds invalid base64: {e}")))?
    } else {
        percent_encoding::percent_decode_str(payload).collect()
    };
    Ok(Resolved::Data { bytes })
}

/// Standard alphabet, padding optional (exporters differ).
fn base64_engine() -> base64::engine::GeneralPurpose {
    let config = base64::engine::GeneralPurposeConfig::new()
        .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent)
        .with_decode_allow_trailing_bits(true);
    base64::engine::GeneralPurpose::new(&base64::alphabet::STANDARD, config)
}

/// Reads a whole file, refusing files larger than `max_bytes` before reading them.
/// `what` names the reference ("buffers[0]", "images[3]") for messages.
pub(crate) fn read_file(
    path: &Path,
    what: &str,
    max_bytes: u64,
    diag: &Diag,
) -> Result<Vec<u8>, SceneError> {
    let io_error = |source| SceneError::Io {
        file: diag.file.clone(),
        what: what.to_owned(),
        path: path.display().to_string(),
        source,
    };
    let len = std::fs::metadata(path).map_err(io_error)?.len();
    if len > max_bytes {
        return Err(diag.too_large(format!("{what} ('{}')", path.display()), len, max_bytes));
    }
    std::fs::read(path).map_err(io_error)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diag() -> Diag {
        Diag::new("test.gltf", false)
    }

    fn inside(dir: &str) -> Option<Base<'_>> {
        Some(Base { dir: Path::new(dir), allow_outside: false })
    }

    #[test]
    fn dot_dot_may_not_leave_the_scene_folder_unless_allowed() {
        for ok in ["a.png", "t/a.png", "t/../a.png", "./t/./../t/a.png", "t%2F..%2Fa.png"] {
            let r = resolve(ok, inside("/d"), "images[0].uri", 1 << 20, &diag());
            assert!(matches!(r, Ok(Resolved::File(_))), "{ok} was refused");
        }
        for bad in ["../a.png", "t/../../a.png", "../../../../etc/passwd", "..%2F..%2Fetc%2Fpasswd"]
        {
            let err = resolve(bad, inside("/d"), "images[0].uri", 1 << 20, &diag())
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(
                err.contains("images[0].uri") && err.contains("outside the scene's folder"),
                "{bad}: {err}"
            );
            let allowed = Some(Base { dir: Path::new("/d"), allow_outside: true });
            match resolve(bad, allowed, "images[0].uri", 1 << 20, &diag()) {
                Ok(Resolved::File(p)) => assert!(p.starts_with("/d")),
                _ => panic!("{bad} refused although allowed"),
            }
        }
    }

    #[test]
    fn percent_escapes_decode_to_utf8_paths() {
        let r = resolve("my%20model%C3%A9.bin", inside("/d"), "buffers[0].uri", 1 << 20, &diag());
        match r {
            Ok(Resolved::File(p)) => assert_eq!(p, Path::new("/d/my modelé.bin")),
            _ => panic!("expected a file path"),
        }
    }

    #[test]
    fn non_utf8_escape_is_an_error_not_a_panic() {
        let err = resolve("bad%FF.bin", inside("/d"), "buffers[0].uri", 1 << 20, &diag())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("buffers[0].uri") && err.contains("UTF-8"), "{err}");
    }

    #[test]
    fn data_uri_base64_with_and_without_padding() {
        for uri in ["data:application/octet-stream;base64,AQID", "data:;base64,AQI"] {
            match resolve(uri, None, "p", 1 << 20, &diag()) {
                Ok(Resolved::Data { bytes, .. }) => assert_eq!(&bytes[..2], &[1, 2]),
                _ => panic!("expected data"),
            }
        }
    }

    #[test]
    fn remote_schemes_are_refused() {
        let e = resolve("https://example.com/a.bin", None, "buffers[0].uri", 1, &diag());
        assert!(e.err().map(|e| e.to_string()).unwrap_or_default().contains("https"));
    }
}
