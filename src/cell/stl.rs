//! STL meshes (binary and ASCII), read for their vertices only: a collision mesh becomes the
//! convex hull of its points, so the triangles' connectivity and normals are not kept.
//!
//! Binary is recognised by its length (exactly `84 + 50 n` bytes for the `n` in the header),
//! whatever the header says: many exporters start binary headers with `solid` too. Anything
//! else must be ASCII (`solid ... endsolid`). Every allocation is bounded by the input's
//! length, and the number of distinct vertices by [`MAX_VERTICES`].

use super::CellError;
use crate::Vec3;
use std::collections::HashSet;
use std::path::Path;

/// Largest mesh file read (bytes).
pub const MAX_BYTES: u64 = 256 << 20;
/// Largest number of distinct vertices in one mesh.
pub const MAX_VERTICES: usize = 1_000_000;

/// The distinct vertices of the STL mesh `bytes` (exact duplicates merged, `-0.0` = `0.0`), in
/// order of first appearance. `file` is only used to name errors.
///
/// Errors: more than [`MAX_BYTES`], a binary length that does not match its triangle count,
/// malformed ASCII, no triangles, non-finite coordinates, more than [`MAX_VERTICES`] vertices.
pub fn parse(bytes: &[u8], file: &Path) -> Result<Vec<Vec3>, CellError> {
    let err = |line: Option<usize>, message: String| CellError {
        file: file.to_path_buf(),
        line,
        key: None,
        message,
    };
    if bytes.len() as u64 > MAX_BYTES {
        return Err(err(
            None,
            format!(
                "mesh is {} bytes, more than the {} MiB limit",
                bytes.len(),
                MAX_BYTES >> 20
            ),
        ));
    }
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if 84 + 50 * n == bytes.len() as u64 {
            return parse_binary(&bytes[84..], n as usize, file);
        }
    }
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    if bytes[start..].starts_with(b"solid") {
        let text = std::str::from_utf8(bytes)
            .map_err(|e| err(None, format!("ASCII STL is not valid UTF-8: {e}")))?;
        return parse_ascii(text, file);
    }
    if bytes.len() < 84 {
        return Err(err(
            None,
            format!(
                "not an STL mesh: {} bytes is shorter than a binary STL header (84) and the text does not start with `solid`",
                bytes.len()
            ),
        ));
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    Err(err(
        None,
        format!(
            "binary STL header gives {n} triangles, which need {} bytes, but the file has {} (and it is not ASCII STL: it does not start with `solid`)",
            84 + 50 * n,
            bytes.len()
        ),
    ))
}

/// Collects distinct vertices.
struct Vertices {
    index: HashSet<[u64; 3]>,
    out: Vec<Vec3>,
}

impl Vertices {
    fn new(capacity_hint: usize) -> Self {
        let cap = capacity_hint.min(MAX_VERTICES);
        Self {
            index: HashSet::with_capacity(cap),
            out: Vec::with_capacity(cap),
        }
    }

    /// Adds `v`; `Err` with the message when it is not finite or one too many.
    fn push(&mut self, v: [f64; 3]) -> Result<(), String> {
        if !v.iter().all(|c| c.is_finite()) {
            return Err(format!("vertex {v:?} is not finite"));
        }
        // `+ 0.0` turns -0.0 into 0.0, so both spellings are one vertex.
        let v = v.map(|c| c + 0.0);
        let key = v.map(f64::to_bits);
        if self.index.insert(key) {
            if self.out.len() == MAX_VERTICES {
                return Err(format!("more than {MAX_VERTICES} distinct vertices"));
            }
            self.out.push(Vec3::from(v));
        }
        Ok(())
    }
}

fn parse_binary(body: &[u8], n: usize, file: &Path) -> Result<Vec<Vec3>, CellError> {
    let err = |message: String| CellError {
        file: file.to_path_buf(),
        line: None,
        key: None,
        message,
    };
    if n == 0 {
        return Err(err("binary STL has no triangles".into()));
    }
    // `body.len() == 50 n` was checked by the caller, so the hint is bounded by the input.
    let mut verts = Vertices::new(3 * n);
    for (t, tri) in body.chunks_exact(50).enumerate() {
        for k in 0..3 {
            let o = 12 + 12 * k;
            let f = |i: usize| {
                let b = [tri[o + i], tri[o + i + 1], tri[o + i + 2], tri[o + i + 3]];
                f64::from(f32::from_le_bytes(b))
            };
            verts
                .push([f(0), f(4), f(8)])
                .map_err(|m| err(format!("triangle {}: {m}", t + 1)))?;
        }
    }
    Ok(verts.out)
}

fn parse_ascii(text: &str, file: &Path) -> Result<Vec<Vec3>, CellError> {
    #[derive(Clone, Copy, PartialEq, Debug)]
    enum State {
        /// Before `solid`, or after `endsolid`.
        Outside,
        /// Inside a solid, between facets.
        Solid,
        /// After `facet` (and its normal).
        Facet,
        /// After `outer loop`.
        Loop,
        /// After `endloop`.
        EndLoop,
    }
    let err = |line: usize, message: String| CellError {
        file: file.to_path_buf(),
        line: Some(line),
        key: None,
        message,
    };
    // A facet takes well over 100 bytes of text, so this bounds the hint by the input.
    let mut verts = Vertices::new(text.len() / 40);
    let mut state = State::Outside;
    let mut loop_vertices = 0usize;
    let mut facets = 0usize;
    let mut last_line = 1;
    let number = |tok: Option<&str>, line: usize, what: &str| -> Result<f64, CellError> {
        let tok = tok.ok_or_else(|| err(line, format!("{what}: expected 3 numbers")))?;
        tok.parse::<f64>()
            .map_err(|_| err(line, format!("{what}: `{tok}` is not a number")))
    };
    for (i, line_text) in text.lines().enumerate() {
        let line = i + 1;
        last_line = line;
        let mut toks = line_text.split_whitespace();
        let Some(word) = toks.next() else { continue };
        match (state, word) {
            // The solid's name is free text: the rest of the line is not read.
            (State::Outside, "solid") => state = State::Solid,
            (State::Solid, "endsolid") => state = State::Outside,
            (State::Solid, "facet") => {
                match toks.next() {
                    Some("normal") => {
                        for _ in 0..3 {
                            number(toks.next(), line, "facet normal")?;
                        }
                    }
                    None => {}
                    Some(t) => return Err(err(line, format!("expected `normal`, found `{t}`"))),
                }
                state = State::Facet;
            }
            (State::Facet, "outer") => {
                if toks.next() != Some("loop") {
                    return Err(err(line, "expected `outer loop`".into()));
                }
                loop_vertices = 0;
                state = State::Loop;
            }
            (State::Loop, "vertex") => {
                let mut v = [0.0; 3];
                for c in &mut v {
                    *c = number(toks.next(), line, "vertex")?;
                }
                verts.push(v).map_err(|m| err(line, m))?;
                loop_vertices += 1;
            }
            (State::Loop, "endloop") => {
                if loop_vertices < 3 {
                    return Err(err(
                        line,
                        format!("a facet needs 3 vertices, this one has {loop_vertices}"),
                    ));
                }
                state = State::EndLoop;
            }
            (State::EndLoop, "endfacet") => {
                facets += 1;
                state = State::Solid;
            }
            (_, w) => {
                let expected = match state {
                    State::Outside => "`solid`",
                    State::Solid => "`facet` or `endsolid`",
                    State::Facet => "`outer loop`",
                    State::Loop => "`vertex` or `endloop`",
                    State::EndLoop => "`endfacet`",
                };
                let w: String = w.chars().take(40).collect();
                return Err(err(line, format!("expected {expected}, found `{w}`")));
            }
        }
        if let Some(t) = toks.next() {
            if !matches!(word, "solid" | "endsolid") {
                let t: String = t.chars().take(40).collect();
                return Err(err(line, format!("unexpected `{t}` after `{word}`")));
            }
        }
    }
    if state != State::Outside {
        return Err(err(
            last_line,
            "ASCII STL ends inside a solid (no `endsolid`)".into(),
        ));
    }
    if facets == 0 {
        return Err(err(last_line, "ASCII STL has no triangles".into()));
    }
    Ok(verts.out)
}
