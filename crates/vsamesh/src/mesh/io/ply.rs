//! PLY reader (G. Turk, "The PLY Polygon File Format", 1994; the variants written by rply,
//! VCG/MeshLab, Blender, VTK and the Stanford scanners).
//!
//! * `format ascii | binary_little_endian | binary_big_endian 1.0`, `comment`, `obj_info`.
//! * Scalar types `char uchar short ushort int uint float double` and their sized aliases
//!   `int8 uint8 int16 uint16 int32 uint32 float32 float64`; lists with any integer count type
//!   and any item type. Properties may come in any order; unknown properties and unknown
//!   elements are skipped (binary: by their sizes; ASCII: by their tokens).
//! * `vertex` with scalar `x y z`; `face` with a `vertex_indices` (or `vertex_index`) list of
//!   integers, polygons of any size, and an optional integer `proxy` property (written by
//!   vsamesh, exposed as [`super::LoadedMesh::face_proxy`]); `tristrips` with a
//!   `vertex_indices` list where `-1` restarts the strip (triangle `i` of a run is
//!   `(sᵢ, sᵢ₊₁, sᵢ₊₂)`, its two first corners swapped when `i` is odd, so all keep one
//!   orientation). Each strip triangle counts as one file face.
//! * ASCII data: one element per line; blank lines are skipped.
//!
//! Before any data is read, the element counts are checked against what the bytes after the
//! header could hold (each element's smallest encoding: its scalar sizes plus list counts in
//! binary, two bytes per property in ASCII), so a lying header is [`IoError::Truncated`] or
//! [`IoError::AbsurdCount`] before anything is allocated.

use super::text::{self, Lines, NumError};
use super::{check_count, Encoding, IoError, Location, RawMesh};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(tok: &[u8]) -> Option<Self> {
        Some(match tok {
            b"char" | b"int8" => Self::I8,
            b"uchar" | b"uint8" => Self::U8,
            b"short" | b"int16" => Self::I16,
            b"ushort" | b"uint16" => Self::U16,
            b"int" | b"int32" => Self::I32,
            b"uint" | b"uint32" => Self::U32,
            b"float" | b"float32" => Self::F32,
            b"double" | b"float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

/// What a property is used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Skip,
    Coord(usize),
    Indices,
    Strip,
    Proxy,
    /// Vertex normal component (point clouds only).
    Normal(usize),
    /// Vertex colour channel (point clouds only).
    Color(usize),
}

#[derive(Debug)]
struct Property {
    name: Vec<u8>,
    kind: Kind,
    role: Role,
}

/// What an element is to vsamesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Use {
    Vertices,
    Faces,
    Strips,
    Skip,
}

#[derive(Debug)]
struct Element {
    name: String,
    used: Use,
    count: u64,
    props: Vec<Property>,
    /// Header line declaring it.
    line: usize,
}

impl Element {
    /// Smallest number of bytes one element can take.
    fn min_bytes(&self, encoding: Encoding) -> u64 {
        if encoding == Encoding::Ascii {
            return 2 * self.props.len() as u64;
        }
        self.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size() as u64,
                Kind::List { count, .. } => count.size() as u64,
            })
            .sum()
    }
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Offset of the first data byte.
    body: usize,
    /// Number of the first data line (ASCII).
    body_line: usize,
}

fn parse_header(bytes: &[u8], name: &str) -> Result<Header, IoError> {
    let file = || name.to_owned();
    let malformed = |line: usize, detail: String| IoError::Malformed {
        file: file(),
        at: Location::line(line),
        detail,
    };
    let mut lines = Lines::new(bytes);
    match lines.next() {
        Some((_, l)) if text::tokens(l).eq([&b"ply"[..]]) => {}
        _ => {
            return Err(malformed(
                1,
                "not a PLY file: the first line is not `ply`".into(),
            ))
        }
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some((no, line)) = lines.next() else {
            return Err(IoError::Truncated {
                file: file(),
                at: Location::line(lines.line()),
                detail: "the header has no `end_header` line".into(),
            });
        };
        let mut toks = text::tokens(line);
        let Some(key) = toks.next() else { continue };
        match key {
            b"comment" | b"obj_info" => {}
            b"format" => {
                encoding = Some(match toks.next() {
                    Some(b"ascii") => Encoding::Ascii,
                    Some(b"binary_little_endian") => Encoding::BinaryLittleEndian,
                    Some(b"binary_big_endian") => Encoding::BinaryBigEndian,
                    other => {
                        return Err(IoError::UnsupportedProperty {
                            file: file(),
                            at: Location::line(no),
                            detail: format!(
                                "PLY format {:?}",
                                text::show(other.unwrap_or_default())
                            ),
                        })
                    }
                });
            }
            b"element" => {
                let (Some(elem), Some(count)) = (toks.next(), toks.next()) else {
                    return Err(malformed(no, "`element` needs a name and a count".into()));
                };
                let count = text::parse_u64(count).ok_or_else(|| IoError::BadNumber {
                    file: file(),
                    at: Location::line(no),
                    token: text::show(count),
                    expected: "an element count",
                })?;
                elements.push(Element {
                    name: String::from_utf8_lossy(elem).into_owned(),
                    used: Use::Skip,
                    count,
                    props: Vec::new(),
                    line: no,
                });
            }
            b"property" => {
                let Some(elem) = elements.last_mut() else {
                    return Err(malformed(no, "`property` before any `element`".into()));
                };
                let unsupported = |tok: &[u8]| IoError::UnsupportedProperty {
                    file: file(),
                    at: Location::line(no),
                    detail: format!("property type {:?}", text::show(tok)),
                };
                let ty = toks.next().unwrap_or_default();
                let kind = if ty == b"list" {
                    let ct = toks.next().unwrap_or_default();
                    let it = toks.next().unwrap_or_default();
                    let count = Scalar::parse(ct)
                        .filter(|s| s.is_int())
                        .ok_or_else(|| unsupported(ct))?;
                    let item = Scalar::parse(it).ok_or_else(|| unsupported(it))?;
                    Kind::List { count, item }
                } else {
                    Kind::Scalar(Scalar::parse(ty).ok_or_else(|| unsupported(ty))?)
                };
                let Some(pname) = toks.next() else {
                    return Err(malformed(no, "`property` without a name".into()));
                };
                elem.props.push(Property {
                    name: pname.to_vec(),
                    kind,
                    role: Role::Skip,
                });
            }
            b"end_header" => break,
            other => {
                return Err(malformed(
                    no,
                    format!(
                        "unknown PLY header line starting with {:?}",
                        text::show(other)
                    ),
                ))
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(malformed(1, "the header has no `format` line".into()));
    };
    Ok(Header {
        encoding,
        elements,
        body: lines.offset(),
        body_line: lines.line() + 1,
    })
}

/// Assigns roles to the properties of the elements vsamesh reads; checks their types. With
/// `attributes`, the vertex normals (`nx ny nz`) and colours (`red green blue`, or
/// `r g b`, `diffuse_red …`) get roles too, when all three of a kind are scalars.
fn assign_roles(header: &mut Header, name: &str, attributes: bool) -> Result<(), IoError> {
    let file = || name.to_owned();
    let mut seen_vertex = false;
    for elem in &mut header.elements {
        let at = Location::line(elem.line);
        match elem.name.as_str() {
            "vertex" if !seen_vertex => {
                seen_vertex = true;
                elem.used = Use::Vertices;
                for (d, axis) in [&b"x"[..], b"y", b"z"].into_iter().enumerate() {
                    let Some(p) = elem.props.iter_mut().find(|p| p.name == axis) else {
                        return Err(IoError::Malformed {
                            file: file(),
                            at,
                            detail: format!(
                                "the vertex element has no `{}` property",
                                char::from(axis[0])
                            ),
                        });
                    };
                    if !matches!(p.kind, Kind::Scalar(_)) {
                        return Err(IoError::UnsupportedProperty {
                            file: file(),
                            at,
                            detail: "a vertex coordinate declared as a list".into(),
                        });
                    }
                    p.role = Role::Coord(d);
                }
                if attributes {
                    assign_attributes(&mut elem.props);
                }
            }
            "face" | "tristrips" => {
                let strips = elem.name == "tristrips";
                elem.used = if strips { Use::Strips } else { Use::Faces };
                let Some(p) = elem
                    .props
                    .iter_mut()
                    .find(|p| p.name == b"vertex_indices" || p.name == b"vertex_index")
                else {
                    return Err(IoError::Malformed {
                        file: file(),
                        at,
                        detail: format!("the {} element has no `vertex_indices` list", elem.name),
                    });
                };
                match p.kind {
                    Kind::List { item, .. } if item.is_int() => {}
                    _ => {
                        return Err(IoError::UnsupportedProperty {
                            file: file(),
                            at,
                            detail: "vertex indices that are not a list of integers".into(),
                        })
                    }
                }
                p.role = if strips { Role::Strip } else { Role::Indices };
                if !strips {
                    if let Some(p) = elem.props.iter_mut().find(|p| p.name == b"proxy") {
                        if !matches!(p.kind, Kind::Scalar(s) if s.is_int()) {
                            return Err(IoError::UnsupportedProperty {
                                file: file(),
                                at,
                                detail: "a face `proxy` property that is not an integer".into(),
                            });
                        }
                        p.role = Role::Proxy;
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Gives the vertex normal and colour properties their roles, for each kind whose three
/// properties all exist as scalars (a partial set is skipped, as unknown properties are).
fn assign_attributes(props: &mut [Property]) {
    type Names = &'static [[&'static [u8]; 3]];
    type MakeRole = fn(usize) -> Role;
    let kinds: [(Names, MakeRole); 2] = [
        (
            &[
                [b"nx", b"ny", b"nz"],
                [b"normal_x", b"normal_y", b"normal_z"],
            ],
            Role::Normal,
        ),
        (
            &[
                [b"red", b"green", b"blue"],
                [b"r", b"g", b"b"],
                [b"diffuse_red", b"diffuse_green", b"diffuse_blue"],
            ],
            Role::Color,
        ),
    ];
    for (names, role) in kinds {
        for set in names {
            let found: Vec<Option<usize>> = set
                .iter()
                .map(|n| {
                    props
                        .iter()
                        .position(|p| p.name == *n && matches!(p.kind, Kind::Scalar(_)))
                })
                .collect();
            if found.iter().all(Option::is_some) {
                for (d, i) in found.into_iter().flatten().enumerate() {
                    props[i].role = role(d);
                }
                break;
            }
        }
    }
}

/// Whether the header of the PLY file `bytes` declares no face: no `face` or `tristrips`
/// element, or only empty ones — a point cloud. `None` when the header cannot be parsed.
pub(crate) fn declares_no_faces(bytes: &[u8]) -> Option<bool> {
    let header = parse_header(bytes, "").ok()?;
    Some(
        header
            .elements
            .iter()
            .all(|e| !(e.name == "face" || e.name == "tristrips") || e.count == 0),
    )
}

pub(crate) fn read(bytes: &[u8], name: &str) -> Result<RawMesh, IoError> {
    read_with(bytes, name, false)
}

/// [`read`]; with `attributes`, also the per-vertex normals and colours
/// ([`RawMesh::normals`], [`RawMesh::colors`]), for point clouds.
pub(crate) fn read_with(bytes: &[u8], name: &str, attributes: bool) -> Result<RawMesh, IoError> {
    read_ply(bytes, name, attributes, true)
}

/// [`read_with`]; `fast` false keeps binary bodies off [`read_fast`] (tests compare the two).
fn read_ply(bytes: &[u8], name: &str, attributes: bool, fast: bool) -> Result<RawMesh, IoError> {
    let file = || name.to_owned();
    let mut header = parse_header(bytes, name)?;
    assign_roles(&mut header, name, attributes)?;
    let remaining = bytes.len().saturating_sub(header.body);

    // counts against limits and against what the remaining bytes can hold
    let mut least: u128 = 0;
    let mut nv = None;
    let (mut cap_v, mut cap_f) = (0, 0);
    for elem in &header.elements {
        let at = Location::line(elem.line);
        let min = elem.min_bytes(header.encoding);
        match elem.used {
            Use::Vertices => {
                let (n, cap) = check_count(name, &at, "vertices", elem.count, min, remaining)?;
                nv = Some(n);
                cap_v = cap;
            }
            Use::Faces | Use::Strips => {
                let (_, cap) = check_count(name, &at, "faces", elem.count, min, remaining)?;
                cap_f += cap;
            }
            Use::Skip => {}
        }
        least = least.saturating_add(u128::from(elem.count) * u128::from(min));
        let slack = u128::from(header.encoding == Encoding::Ascii);
        if least > remaining as u128 + slack {
            return Err(IoError::Truncated {
                file: file(),
                at,
                detail: format!(
                    "the header declares {} `{}` elements; with those before it they need at \
                     least {least} bytes, but only {remaining} bytes follow the header",
                    elem.count, elem.name
                ),
            });
        }
    }
    let Some(nv) = nv else {
        return Err(IoError::Malformed {
            file: file(),
            at: Location::line(1),
            detail: "the header declares no `vertex` element".into(),
        });
    };
    let mut raw = RawMesh::with_capacity(cap_v, cap_f);
    raw.encoding = header.encoding;
    let mut float_color = false;
    if let Some(v) = header.elements.iter().find(|e| e.used == Use::Vertices) {
        if v.props.iter().any(|p| matches!(p.role, Role::Normal(_))) {
            raw.normals = Some(Vec::with_capacity(cap_v));
        }
        if v.props.iter().any(|p| matches!(p.role, Role::Color(_))) {
            raw.colors = Some(Vec::with_capacity(cap_v));
            float_color = v.props.iter().any(|p| {
                matches!(p.role, Role::Color(_)) && matches!(p.kind, Kind::Scalar(s) if !s.is_int())
            });
        }
    }
    let mut sink = Sink {
        raw,
        nv,
        proxy: None,
        strip: Strip::default(),
        float_color,
    };
    let body = bytes.get(header.body..).unwrap_or_default();
    match header.encoding {
        Encoding::Ascii if read_ascii_parallel(&header, body, &mut sink) => {}
        Encoding::Ascii => read_ascii(&header, body, name, &mut sink)?,
        Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
            read_binary(&header, bytes, name, &mut sink, fast)?
        }
    }
    let mut raw = sink.raw;
    raw.face_proxy = sink.proxy;
    Ok(raw)
}

/// Where element values go, shared by the ASCII and binary paths.
struct Sink {
    raw: RawMesh,
    /// Declared vertex count, which every index is checked against.
    nv: usize,
    proxy: Option<Vec<u32>>,
    strip: Strip,
    /// Whether the vertex colours are floats in `[0, 1]` (else integers in `0..=255`).
    float_color: bool,
}

/// An empty sink (a chunk's, in [`read_ascii_parallel`]: no proxies, no attributes).
impl Default for Sink {
    fn default() -> Self {
        Self {
            raw: RawMesh::with_capacity(0, 0),
            nv: 0,
            proxy: None,
            strip: Strip::default(),
            float_color: false,
        }
    }
}

/// The last two indices of the current triangle strip and the parity of the next triangle.
#[derive(Default)]
struct Strip {
    a: Option<u32>,
    b: Option<u32>,
    odd: bool,
}

impl Sink {
    /// A polygon index; `Err(())` when out of range.
    #[inline]
    fn index(&mut self, v: i64) -> Result<(), ()> {
        if v < 0 || v >= self.nv as i64 {
            return Err(());
        }
        self.raw.indices.push(v as u32);
        Ok(())
    }

    /// Closes a face (polygon or strip triangle) with its proxy id.
    #[inline]
    fn end_face(&mut self, proxy: u32) -> Result<(), ()> {
        self.raw.end_face().ok_or(())?;
        if let Some(p) = &mut self.proxy {
            p.push(proxy);
        }
        Ok(())
    }

    /// A tristrip index; `-1` restarts the strip.
    fn strip(&mut self, v: i64) -> Result<(), ()> {
        if v == -1 {
            self.strip = Strip::default();
            return Ok(());
        }
        if v < 0 || v >= self.nv as i64 {
            return Err(());
        }
        let v = v as u32;
        let s = &mut self.strip;
        if let (Some(a), Some(b)) = (s.a, s.b) {
            let tri = if s.odd { [b, a, v] } else { [a, b, v] };
            s.odd = !s.odd;
            self.raw.indices.extend_from_slice(&tri);
            self.end_face(0)?;
        }
        let s = &mut self.strip;
        s.a = s.b;
        s.b = Some(v);
        Ok(())
    }

    /// Starts an element that carries proxies: faces read before get proxy 0.
    fn start_proxies(&mut self) {
        if self.proxy.is_none() {
            self.proxy = Some(vec![0; self.raw.num_faces()]);
        }
    }
}

fn index_error(name: &str, at: Location, index: i64, nv: usize) -> IoError {
    IoError::IndexOutOfRange {
        file: name.to_owned(),
        at,
        index,
        vertices: nv,
    }
}

fn too_many_corners(name: &str, at: Location) -> IoError {
    IoError::AbsurdCount {
        file: name.to_owned(),
        at,
        what: "face corners",
        count: u64::from(u32::MAX) + 1,
        max: u64::from(u32::MAX),
    }
}

/// Reads an ASCII body in parallel chunks ([`text::read_lines_parallel`]) when every element
/// is of a [`FastLine`] layout (plain vertices, faces of one `vertex_indices` list): each line's
/// number gives its element, each chunk is read by [`FastLine::read`] into its own arrays, and
/// the arrays are joined in chunk order. Returns `false`, with `sink` untouched, when it does
/// not apply or any line is not one the fast readers take whole (a blank or malformed line, an
/// index out of range, a line count that is not the header's): [`read_ascii`] then reads the
/// whole body and reports the error, so errors are unchanged.
fn read_ascii_parallel(header: &Header, body: &[u8], sink: &mut Sink) -> bool {
    if sink.proxy.is_some() || sink.raw.normals.is_some() || sink.raw.colors.is_some() {
        return false;
    }
    // the elements that take lines, with the line each starts at
    let mut layout: Vec<(&Element, FastLine, usize)> = Vec::new();
    let mut lines = 0usize;
    for elem in header.elements.iter().filter(|e| !e.props.is_empty()) {
        let fast = FastLine::of(elem);
        if fast == FastLine::None || elem.props.iter().any(|p| p.role == Role::Proxy) {
            return false;
        }
        layout.push((elem, fast, lines));
        // bounded by the check against the remaining bytes
        lines += elem.count as usize;
    }
    let nv = sink.nv;
    // per chunk: its arrays, and the element of the line read last
    let parts = text::read_lines_parallel(
        body,
        Some(lines),
        |_| true,
        |n, line, part: &mut (Sink, usize)| {
            let (local, e) = part;
            // the element of line n: the last one starting at or before it
            while *e + 1 < layout.len() && layout[*e + 1].2 <= n {
                *e += 1;
            }
            let (elem, fast, _) = layout[*e];
            local.nv = nv;
            fast.read(elem, line, local)
        },
    );
    let Some(parts) = parts else {
        return false;
    };
    // every offset must fit u32, as `end_face` checks
    let corners: usize = parts.iter().map(|p| p.0.raw.indices.len()).sum();
    if u32::try_from(corners).is_err() {
        return false;
    }
    let raw = &mut sink.raw;
    for (part, _) in parts {
        raw.positions.extend_from_slice(&part.raw.positions);
        raw.append_faces(&part.raw, |i| i);
    }
    true
}

fn read_ascii(header: &Header, body: &[u8], name: &str, sink: &mut Sink) -> Result<(), IoError> {
    let file = || name.to_owned();
    let mut lines = Lines::starting_at(body, header.body_line);
    for elem in &header.elements {
        if elem.props.is_empty() {
            continue;
        }
        if elem.props.iter().any(|p| p.role == Role::Proxy) {
            sink.start_proxies();
        }
        let fast = FastLine::of(elem);
        // bounded by the check against the remaining bytes
        let count = elem.count as usize;
        for i in 0..count {
            let Some((no, line)) = lines.next_content(false) else {
                return Err(IoError::Truncated {
                    file: file(),
                    at: Location::line(lines.line()),
                    detail: format!(
                        "the file ends after {i} of the {count} `{}` elements",
                        elem.name
                    ),
                });
            };
            if fast.read(elem, line, sink) {
                continue;
            }
            let at = || Location::text(&elem.name, i, no);
            let mut toks = text::tokens(line);
            let mut p = [0.0; 3];
            let mut attr = Attributes::default();
            let mut proxy = 0;
            for prop in &elem.props {
                let mut next = || {
                    toks.next().ok_or_else(|| IoError::CountMismatch {
                        file: file(),
                        at: at(),
                        detail: format!(
                            "the line ends before property `{}`",
                            String::from_utf8_lossy(&prop.name)
                        ),
                    })
                };
                let int = |tok: &[u8], expected| {
                    text::parse_i64(tok).ok_or_else(|| IoError::BadNumber {
                        file: file(),
                        at: at(),
                        token: text::show(tok),
                        expected,
                    })
                };
                match (prop.kind, prop.role) {
                    (
                        Kind::Scalar(_),
                        role @ (Role::Coord(_) | Role::Normal(_) | Role::Color(_)),
                    ) => {
                        let tok = next()?;
                        let slot = match role {
                            Role::Normal(d) => &mut attr.normal[d],
                            Role::Color(d) => &mut attr.color[d],
                            Role::Coord(d) => &mut p[d],
                            _ => continue,
                        };
                        *slot = match text::parse_f64(tok) {
                            Ok(v) => v,
                            Err(NumError::NonFinite(value)) => {
                                return Err(IoError::NonFinite {
                                    file: file(),
                                    at: at(),
                                    value,
                                })
                            }
                            Err(NumError::Bad) => {
                                return Err(IoError::BadNumber {
                                    file: file(),
                                    at: at(),
                                    token: text::show(tok),
                                    expected: if matches!(role, Role::Coord(_)) {
                                        "a coordinate"
                                    } else {
                                        "a number"
                                    },
                                })
                            }
                        };
                    }
                    (Kind::Scalar(_), Role::Proxy) => {
                        let tok = next()?;
                        proxy = u32::try_from(int(tok, "a proxy id")?).map_err(|_| {
                            IoError::BadNumber {
                                file: file(),
                                at: at(),
                                token: text::show(tok),
                                expected: "a proxy id in 0..2³²",
                            }
                        })?;
                    }
                    (Kind::Scalar(_), _) => {
                        next()?;
                    }
                    (Kind::List { .. }, role) => {
                        let tok = next()?;
                        let n = int(tok, "a list count")?;
                        let n = u64::try_from(n).map_err(|_| IoError::BadNumber {
                            file: file(),
                            at: at(),
                            token: text::show(tok),
                            expected: "a non-negative list count",
                        })?;
                        for j in 0..n {
                            let tok = toks.next().ok_or_else(|| IoError::CountMismatch {
                                file: file(),
                                at: at(),
                                detail: format!(
                                    "the list declares {n} entries, the line holds {j}"
                                ),
                            })?;
                            match role {
                                Role::Indices => {
                                    let v = int(tok, "a vertex index")?;
                                    sink.index(v)
                                        .map_err(|()| index_error(name, at(), v, sink.nv))?;
                                }
                                Role::Strip => {
                                    let v = int(tok, "a vertex index")?;
                                    sink.strip(v)
                                        .map_err(|()| index_error(name, at(), v, sink.nv))?;
                                }
                                _ => {}
                            }
                        }
                    }
                }
            }
            if toks.next().is_some() {
                return Err(IoError::CountMismatch {
                    file: file(),
                    at: at(),
                    detail: format!(
                        "more values than the {} properties of `{}`",
                        elem.props.len(),
                        elem.name
                    ),
                });
            }
            finish_element(elem, sink, p, &attr, proxy)
                .map_err(|()| too_many_corners(name, at()))?;
        }
    }
    if let Some((no, _)) = lines.next_content(false) {
        return Err(IoError::CountMismatch {
            file: file(),
            at: Location::line(no),
            detail: "data after the last element the header declares".into(),
        });
    }
    Ok(())
}

/// The per-vertex attributes of one vertex as read (point clouds only).
#[derive(Default)]
struct Attributes {
    normal: [f64; 3],
    /// As written: `0..=255` for integer channels, `[0, 1]` for float ones.
    color: [f64; 3],
}

/// The common element layouts read without the general per-property dispatch: a vertex of
/// scalars only, a face of one `vertex_indices` list. A line the fast reader cannot take whole
/// (anything malformed, an index out of range) is left untouched for the general reader, which
/// then reports it, so errors are the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FastLine {
    Vertex,
    Face,
    None,
}

impl FastLine {
    fn of(elem: &Element) -> Self {
        match elem.used {
            Use::Vertices if elem.props.iter().all(|p| matches!(p.kind, Kind::Scalar(_))) => {
                Self::Vertex
            }
            Use::Faces
                if elem.props.len() == 1
                    && matches!(elem.props[0].kind, Kind::List { .. })
                    && elem.props[0].role == Role::Indices =>
            {
                Self::Face
            }
            _ => Self::None,
        }
    }

    /// Reads `line` into `sink` when it is a well-formed element of this layout; `false`
    /// (and `sink` unchanged) otherwise.
    #[inline]
    fn read(self, elem: &Element, line: &[u8], sink: &mut Sink) -> bool {
        let mut toks = text::tokens(line);
        match self {
            // a point cloud's normals and colours are read by the general reader
            Self::Vertex if sink.raw.normals.is_some() || sink.raw.colors.is_some() => false,
            Self::Vertex => {
                let mut p = [0.0; 3];
                for prop in &elem.props {
                    if let Role::Coord(d) = prop.role {
                        let Some(v) = toks.next_f64() else {
                            return false;
                        };
                        p[d] = v;
                    } else if toks.next().is_none() {
                        return false;
                    }
                }
                if toks.next().is_some() {
                    return false;
                }
                sink.raw.positions.push(p);
                true
            }
            Self::Face => {
                let Some(n) = toks.next_u64() else {
                    return false;
                };
                let start = sink.raw.indices.len();
                let nv = sink.nv as u64;
                for _ in 0..n {
                    match toks.next_u64() {
                        Some(v) if v < nv => sink.raw.indices.push(v as u32),
                        _ => {
                            sink.raw.indices.truncate(start);
                            return false;
                        }
                    }
                }
                if toks.next().is_some() || sink.end_face(0).is_err() {
                    sink.raw.indices.truncate(start);
                    return false;
                }
                true
            }
            Self::None => false,
        }
    }
}

/// Stores a finished vertex or face.
#[inline]
fn finish_element(
    elem: &Element,
    sink: &mut Sink,
    p: [f64; 3],
    attr: &Attributes,
    proxy: u32,
) -> Result<(), ()> {
    match elem.used {
        Use::Vertices => {
            sink.raw.positions.push(p);
            if let Some(n) = &mut sink.raw.normals {
                n.push(attr.normal);
            }
            if let Some(c) = &mut sink.raw.colors {
                let scale = if sink.float_color { 255.0 } else { 1.0 };
                c.push(
                    attr.color
                        .map(|v| (v * scale).round().clamp(0.0, 255.0) as u8),
                );
            }
        }
        Use::Faces => sink.end_face(proxy)?,
        Use::Strips => sink.strip = Strip::default(),
        Use::Skip => {}
    }
    Ok(())
}

/// Bounds-checked reading of binary scalars.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    big: bool,
}

impl Reader<'_> {
    #[inline]
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let end = self.pos.checked_add(N)?;
        let b: [u8; N] = self.bytes.get(self.pos..end)?.try_into().ok()?;
        self.pos = end;
        Some(b)
    }

    #[inline]
    fn f64(&mut self, s: Scalar) -> Option<f64> {
        Some(match s {
            Scalar::F32 => {
                let b = self.take::<4>()?;
                f64::from(if self.big {
                    f32::from_be_bytes(b)
                } else {
                    f32::from_le_bytes(b)
                })
            }
            Scalar::F64 => {
                let b = self.take::<8>()?;
                if self.big {
                    f64::from_be_bytes(b)
                } else {
                    f64::from_le_bytes(b)
                }
            }
            _ => self.int(s)? as f64,
        })
    }

    /// An integer scalar; floats are truncated (only called for integer types).
    #[inline]
    fn int(&mut self, s: Scalar) -> Option<i64> {
        macro_rules! read {
            ($t:ty, $n:literal) => {{
                let b = self.take::<$n>()?;
                i64::from(if self.big {
                    <$t>::from_be_bytes(b)
                } else {
                    <$t>::from_le_bytes(b)
                })
            }};
        }
        Some(match s {
            Scalar::I8 => read!(i8, 1),
            Scalar::U8 => read!(u8, 1),
            Scalar::I16 => read!(i16, 2),
            Scalar::U16 => read!(u16, 2),
            Scalar::I32 => read!(i32, 4),
            Scalar::U32 => read!(u32, 4),
            Scalar::F32 | Scalar::F64 => self.f64(s)? as i64,
        })
    }

    /// Skips `n` items of `size` bytes.
    fn skip(&mut self, n: u64, size: usize) -> Option<()> {
        let len = usize::try_from(n).ok()?.checked_mul(size)?;
        let end = self.pos.checked_add(len)?;
        if end > self.bytes.len() {
            return None;
        }
        self.pos = end;
        Some(())
    }

    fn left(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }
}

/// The fast path of [`read_binary`] for the usual layouts: vertices whose properties are all
/// scalars, with `float` or `double` coordinates (no point-cloud attributes kept), and faces
/// with one index list (`uchar` counts, 32-bit little-endian indices) and nothing else. Reads whole elements from `r` while each reads
/// cleanly and returns how many it read; at the first one it does not (truncated, with a
/// non-finite value or an index out of range), `r` and `sink` are as before that element and
/// the general loop takes over, so every error is the general loop's. Any other element: 0.
fn read_fast(elem: &Element, r: &mut Reader, sink: &mut Sink) -> usize {
    let count = elem.count as usize;
    match elem.used {
        Use::Vertices if sink.raw.normals.is_none() && sink.raw.colors.is_none() => {
            // (offset in the record, type, coordinate or none) of every value to check
            let mut checked = Vec::new();
            let mut size = 0;
            for prop in &elem.props {
                let Kind::Scalar(s) = prop.kind else {
                    return 0;
                };
                match (prop.role, s) {
                    (
                        Role::Coord(_) | Role::Normal(_) | Role::Color(_),
                        Scalar::F32 | Scalar::F64,
                    ) => {
                        let coord = match prop.role {
                            Role::Coord(d) => Some(d),
                            _ => None,
                        };
                        checked.push((size, s, coord));
                    }
                    (Role::Coord(_) | Role::Normal(_) | Role::Color(_) | Role::Proxy, _) => {
                        return 0
                    }
                    _ => {}
                }
                size += s.size();
            }
            let big = r.big;
            for i in 0..count {
                let Some(rec) = r.bytes.get(r.pos..r.pos + size) else {
                    return i;
                };
                let mut p = [0.0; 3];
                for &(o, s, coord) in &checked {
                    let mut value = Reader {
                        bytes: rec,
                        pos: o,
                        big,
                    };
                    let Some(v) = value.f64(s).filter(|v| v.is_finite()) else {
                        return i;
                    };
                    if let Some(d) = coord {
                        p[d] = v;
                    }
                }
                sink.raw.positions.push(p);
                r.pos += size;
            }
            count
        }
        Use::Faces => {
            let [Property {
                kind: Kind::List { count: cs, item },
                role: Role::Indices,
                ..
            }] = elem.props.as_slice()
            else {
                return 0;
            };
            // the usual layout, decoded in place: `uchar` counts, 32-bit little-endian indices
            if *cs != Scalar::U8 || !matches!(item, Scalar::I32 | Scalar::U32) || r.big {
                return 0;
            }
            let signed = *item == Scalar::I32;
            let nv = sink.nv as i64;
            for i in 0..count {
                let n = usize::from(r.bytes.get(r.pos).copied().unwrap_or(0));
                let Some(list) = r.bytes.get(r.pos + 1..r.pos + 1 + 4 * n) else {
                    return i;
                };
                let corners = sink.raw.indices.len();
                for b in list.chunks_exact(4) {
                    let b = [b[0], b[1], b[2], b[3]];
                    let v = if signed {
                        i64::from(i32::from_le_bytes(b))
                    } else {
                        i64::from(u32::from_le_bytes(b))
                    };
                    if v < 0 || v >= nv {
                        sink.raw.indices.truncate(corners);
                        return i;
                    }
                    sink.raw.indices.push(v as u32);
                }
                if sink.end_face(0).is_err() {
                    sink.raw.indices.truncate(corners);
                    return i;
                }
                r.pos += 1 + 4 * n;
            }
            count
        }
        _ => 0,
    }
}

/// The binary body; `fast` tries [`read_fast`] on each element first.
fn read_binary(
    header: &Header,
    bytes: &[u8],
    name: &str,
    sink: &mut Sink,
    fast: bool,
) -> Result<(), IoError> {
    let file = || name.to_owned();
    let mut r = Reader {
        bytes,
        pos: header.body,
        big: header.encoding == Encoding::BinaryBigEndian,
    };
    for elem in &header.elements {
        if elem.props.is_empty() {
            continue;
        }
        if elem.props.iter().any(|p| p.role == Role::Proxy) {
            sink.start_proxies();
        }
        let count = elem.count as usize;
        let done = if fast {
            read_fast(elem, &mut r, sink)
        } else {
            0
        };
        for i in done..count {
            let at = |pos: usize| Location::binary(&elem.name, i, pos);
            let truncated = |pos: usize| IoError::Truncated {
                file: file(),
                at: at(pos),
                detail: format!(
                    "the file ends inside element {i} of the {count} `{}` elements",
                    elem.name
                ),
            };
            let mut p = [0.0; 3];
            let mut attr = Attributes::default();
            let mut proxy = 0;
            for prop in &elem.props {
                let start = r.pos;
                match (prop.kind, prop.role) {
                    (
                        Kind::Scalar(s),
                        role @ (Role::Coord(_) | Role::Normal(_) | Role::Color(_)),
                    ) => {
                        let v = r.f64(s).ok_or_else(|| truncated(start))?;
                        if !v.is_finite() {
                            return Err(IoError::NonFinite {
                                file: file(),
                                at: at(start),
                                value: v,
                            });
                        }
                        match role {
                            Role::Normal(d) => attr.normal[d] = v,
                            Role::Color(d) => attr.color[d] = v,
                            Role::Coord(d) => p[d] = v,
                            _ => {}
                        }
                    }
                    (Kind::Scalar(s), Role::Proxy) => {
                        let v = r.int(s).ok_or_else(|| truncated(start))?;
                        proxy = u32::try_from(v).map_err(|_| IoError::Malformed {
                            file: file(),
                            at: at(start),
                            detail: format!("negative proxy id {v}"),
                        })?;
                    }
                    (Kind::Scalar(s), _) => {
                        r.skip(1, s.size()).ok_or_else(|| truncated(start))?;
                    }
                    (Kind::List { count, item }, role) => {
                        let n = r.int(count).ok_or_else(|| truncated(start))?;
                        let n = u64::try_from(n).map_err(|_| IoError::Malformed {
                            file: file(),
                            at: at(start),
                            detail: format!("negative list count {n}"),
                        })?;
                        if n.saturating_mul(item.size() as u64) > r.left() as u64 {
                            return Err(IoError::Truncated {
                                file: file(),
                                at: at(start),
                                detail: format!(
                                    "a list of {n} entries, but only {} bytes remain",
                                    r.left()
                                ),
                            });
                        }
                        match role {
                            Role::Indices | Role::Strip => {
                                for _ in 0..n {
                                    let pos = r.pos;
                                    let v = r.int(item).ok_or_else(|| truncated(pos))?;
                                    let ok = if role == Role::Indices {
                                        sink.index(v)
                                    } else {
                                        sink.strip(v)
                                    };
                                    ok.map_err(|()| index_error(name, at(pos), v, sink.nv))?;
                                }
                            }
                            _ => r.skip(n, item.size()).ok_or_else(|| truncated(start))?,
                        }
                    }
                }
            }
            let pos = r.pos;
            finish_element(elem, sink, p, &attr, proxy)
                .map_err(|()| too_many_corners(name, at(pos)))?;
        }
    }
    let rest = bytes.get(r.pos..).unwrap_or_default();
    if !rest.iter().all(|&b| text::is_space(b)) {
        return Err(IoError::CountMismatch {
            file: file(),
            at: Location {
                byte: Some(r.pos),
                ..Location::default()
            },
            detail: format!(
                "{} bytes after the last element the header declares",
                rest.len()
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A binary PLY of 5 vertices (`x y z` as `coord`, with a skipped `uchar` between y and
    /// z) and 3 faces (a quad and two triangles) with the index list `list`.
    fn binary_ply(big: bool, coord: &str, list: &str) -> Vec<u8> {
        let encoding = if big { "big" } else { "little" };
        let mut b = format!(
            "ply\nformat binary_{encoding}_endian 1.0\nelement vertex 5\nproperty {coord} x\n\
             property {coord} y\nproperty uchar flags\nproperty {coord} z\nelement face 3\n\
             property list {list} vertex_indices\nend_header\n"
        )
        .into_bytes();
        let push = |b: &mut Vec<u8>, le: &[u8], be: &[u8]| b.extend(if big { be } else { le });
        for v in 0..5u8 {
            for (d, c) in [f64::from(v), f64::from(v % 2), 0.5 * f64::from(v)]
                .iter()
                .enumerate()
            {
                if coord == "float" {
                    push(
                        &mut b,
                        &(*c as f32).to_le_bytes(),
                        &(*c as f32).to_be_bytes(),
                    );
                } else {
                    push(&mut b, &c.to_le_bytes(), &c.to_be_bytes());
                }
                if d == 1 {
                    b.push(7);
                }
            }
        }
        let (count, item) = list.split_once(' ').unwrap_or_default();
        for face in [&[0u32, 1, 2, 3][..], &[1, 2, 4], &[0, 3, 4]] {
            match count {
                "ushort" => push(
                    &mut b,
                    &(face.len() as u16).to_le_bytes(),
                    &(face.len() as u16).to_be_bytes(),
                ),
                _ => b.push(face.len() as u8),
            }
            for &v in face {
                if item == "uchar" {
                    b.push(v as u8);
                } else {
                    push(&mut b, &v.to_le_bytes(), &v.to_be_bytes());
                }
            }
        }
        b
    }

    fn outcome(r: Result<RawMesh, IoError>) -> String {
        match r {
            Ok(m) => format!("{:?} {:?} {:?}", m.positions, m.indices, m.offsets),
            Err(e) => format!("{e} / {e:?}"),
        }
    }

    /// The fast path of the binary reader gives what the general loop gives, value for value
    /// and error for error: on whole files of several layouts, on every truncation, and with
    /// every byte of the body set to values that break it (a NaN's or infinity's bytes, an
    /// index past the vertices, a negative one, a count past the end).
    #[test]
    fn the_fast_binary_path_reads_and_fails_as_the_general_loop() {
        let mut cases = 0;
        for big in [false, true] {
            for coord in ["float", "double"] {
                for list in ["uchar int", "uchar uint", "ushort int", "uchar uchar"] {
                    let file = binary_ply(big, coord, list);
                    let body = file
                        .windows(11)
                        .position(|w| w == b"end_header\n")
                        .unwrap_or(0)
                        + 11;
                    let mut variants = vec![file.clone()];
                    for len in body..file.len() {
                        variants.push(file[..len].to_vec());
                    }
                    for at in body..file.len() {
                        for byte in [0xFF, 0x7F, 0x80, 0x05, 0x63] {
                            let mut f = file.clone();
                            f[at] = byte;
                            variants.push(f);
                        }
                    }
                    for f in &variants {
                        let fast = outcome(read_ply(f, "t.ply", false, true));
                        let general = outcome(read_ply(f, "t.ply", false, false));
                        assert_eq!(fast, general, "{big} {coord} {list}");
                        cases += 1;
                    }
                    let whole = outcome(read_ply(&file, "t.ply", false, true));
                    assert!(whole.contains("[0, 1, 2, 3, 1, 2, 4, 0, 3, 4]"), "{whole}");
                }
            }
        }
        assert!(cases > 5000);
    }
}
