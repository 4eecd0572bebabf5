//! The parsed form of a scene file: plain serde data that mirrors the text.
//!
//! Everything here derives `Serialize`, `Deserialize` and `PartialEq`, rejects
//! unknown fields, and keeps optional values as `Option` so that a description
//! written back out says what the original said (parse → serialize → parse
//! gives an equal value).

use serde::de::{
    self, DeserializeSeed, EnumAccess, IgnoredAny, IntoDeserializer, MapAccess, SeqAccess,
    Unexpected, VariantAccess, Visitor,
};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

pub use crate::settings::RenderDesc;

/// Serde reads a derived struct from a map *or* from a sequence of its
/// fields in order (`[null, null, {}, {...}]`, a camera as
/// `[[0, 0, 5], [0, 0, 0], [0, 1, 0], 45]`), which no scene file means.
/// The structs below derive their (de)serializers as inherent functions
/// (`remote = "Self"`), and the trait impls here read them through
/// [`MapOnly`], which asks the format for a map only.
macro_rules! map_only_serde {
    ($($ty:ident),*) => {$(
        impl<'de> Deserialize<'de> for $ty {
            fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<$ty, D::Error> {
                $ty::deserialize(MapOnly(deserializer))
            }
        }
        impl Serialize for $ty {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                $ty::serialize(self, serializer)
            }
        }
    )*};
}

map_only_serde!(SceneFile, Camera, LightDesc, RenderDesc);

/// A deserializer that reads whatever is asked of it as a map, and hands
/// the struct's visitor only maps (see [`map_only_serde`]): a sequence is
/// then a type error of the format, with its line and column. (JSON's
/// `deserialize_map` refuses sequences itself; TOML's passes them on.)
struct MapOnly<D>(D);

impl<'de, D: Deserializer<'de>> Deserializer<'de> for MapOnly<D> {
    type Error = D::Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
        self.0.deserialize_map(MapOnlyVisitor(visitor))
    }

    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf option unit unit_struct newtype_struct seq tuple
        tuple_struct map struct enum identifier ignored_any
    }
}

/// A visitor that accepts maps only, and otherwise expects what `V` does.
struct MapOnlyVisitor<V>(V);

impl<'de, V: Visitor<'de>> Visitor<'de> for MapOnlyVisitor<V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.0.expecting(f)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
        self.0.visit_map(map)
    }
}

/// A whole scene file: the shape tree plus optional camera, lights and render settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    remote = "Self",
    deny_unknown_fields,
    expecting = "a scene: a table/object with `shape` and optional `camera`, `lights`, `render`"
)]
pub struct SceneFile {
    /// The camera; [`Camera::default`] when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<Camera>,
    /// The lights; one key light ([`Light::default_key`](crate::Light::default_key))
    /// when absent, none when given as an empty list.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lights: Option<Vec<LightDesc>>,
    /// Render settings as written (each one optional).
    #[serde(default, skip_serializing_if = "RenderDesc::is_default")]
    pub render: RenderDesc,
    /// The root of the shape tree.
    pub shape: ShapeDesc,
}

impl SceneFile {
    /// A scene with only a shape: default camera, lights and settings.
    #[must_use]
    pub fn new(shape: ShapeDesc) -> SceneFile {
        SceneFile {
            camera: None,
            lights: None,
            render: RenderDesc::default(),
            shape,
        }
    }
}

/// A camera: a pinhole (`fov`), or orthographic (`projection =
/// "orthographic"` with the view's `height` in world units). Every field has
/// a default, so `[camera]` with only `fov = 30` is fine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    remote = "Self",
    default,
    deny_unknown_fields,
    expecting = "a camera: a table/object with `position`, `look_at`, `up`, `fov`, `projection`, `height`"
)]
pub struct Camera {
    /// Eye position; default `[0, 0, 5]`.
    pub position: [f32; 3],
    /// The point the camera looks at; default the origin.
    pub look_at: [f32; 3],
    /// The up direction; default the scene's up axis (the `up` render
    /// setting), `[0, 1, 0]` when that is not set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub up: Option<[f32; 3]>,
    /// Vertical field of view in degrees (perspective); default 45.
    pub fov: f32,
    /// `"perspective"` (the default) or `"orthographic"`.
    #[serde(skip_serializing_if = "ProjectionKind::is_perspective")]
    pub projection: ProjectionKind,
    /// Height of the view in world units; orthographic cameras need it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<f32>,
}

/// The projection of a scene's camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProjectionKind {
    /// A pinhole with a field of view (`fov`).
    #[default]
    Perspective,
    /// Parallel rays; the view is `height` world units tall.
    Orthographic,
}

impl ProjectionKind {
    fn is_perspective(&self) -> bool {
        *self == ProjectionKind::Perspective
    }
}

impl Default for Camera {
    fn default() -> Camera {
        Camera {
            position: [0.0, 0.0, 5.0],
            look_at: [0.0, 0.0, 0.0],
            up: None,
            fov: 45.0,
            projection: ProjectionKind::Perspective,
            height: None,
        }
    }
}

impl Camera {
    /// The up vector: as written, else `[0, 1, 0]`.
    #[must_use]
    pub fn up_vector(&self) -> [f32; 3] {
        self.up.unwrap_or([0.0, 1.0, 0.0])
    }

    /// The default camera of a world whose up axis is `up`: [`Camera::default`]
    /// turned from y up to `up` (for `"z"`: at `[0, -5, 0]`, z up).
    #[must_use]
    pub fn default_for(up: sdfray_render::UpAxis) -> Camera {
        let d = Camera::default();
        Camera {
            position: up.world_from_y_up(glam::Vec3::from(d.position)).to_array(),
            up: Some(up.vector().to_array()),
            ..d
        }
    }

    /// The tracer's projection, or why the keys make none.
    pub fn projection(&self) -> Result<sdfray_trace::Projection, String> {
        match (self.projection, self.height) {
            (ProjectionKind::Perspective, None) => Ok(sdfray_trace::Projection::Perspective),
            (ProjectionKind::Perspective, Some(_)) => Err(
                "`height` is the view of an orthographic camera: add `projection = \"orthographic\"` or drop it"
                    .into(),
            ),
            (ProjectionKind::Orthographic, Some(height)) => {
                Ok(sdfray_trace::Projection::Orthographic { height })
            }
            (ProjectionKind::Orthographic, None) => Err(
                "an orthographic camera needs `height`, the view's height in world units".into(),
            ),
        }
    }

    /// The tracer's camera (not checked beyond its projection keys).
    pub fn to_trace(&self) -> Result<sdfray_trace::Camera, String> {
        Ok(sdfray_trace::Camera {
            position: self.position.into(),
            look_at: self.look_at.into(),
            up: self.up_vector().into(),
            fov: self.fov,
            projection: self.projection()?,
        })
    }
}

fn white() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}

/// A light as written: give exactly one of `direction` (a directional light)
/// or `position` (a point light).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    remote = "Self",
    deny_unknown_fields,
    expecting = "a light: a table/object with `direction` or `position`"
)]
pub struct LightDesc {
    /// The direction the light travels (from the light into the scene):
    /// `[0, -1, 0]` shines straight down. Need not be unit length.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f32; 3]>,
    /// The position of a point light.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f32; 3]>,
    /// Linear RGB colour; default white `[1, 1, 1]`.
    #[serde(default = "white")]
    pub color: [f32; 3],
    /// Intensity multiplier; default 1.
    #[serde(default = "one")]
    pub intensity: f32,
}
/// A number (the same on all three axes) or an `[x, y, z]` list.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScalarOrVec3 {
    /// One number for all three axes.
    Scalar(f32),
    /// One number per axis.
    Vector([f32; 3]),
}

impl ScalarOrVec3 {
    /// The three components.
    #[must_use]
    pub fn to_array(self) -> [f32; 3] {
        match self {
            ScalarOrVec3::Scalar(s) => [s; 3],
            ScalarOrVec3::Vector(v) => v,
        }
    }

    /// The three components as a vector.
    #[must_use]
    pub fn to_vec3(self) -> glam::Vec3 {
        glam::Vec3::from(self.to_array())
    }
}

impl From<f32> for ScalarOrVec3 {
    fn from(s: f32) -> ScalarOrVec3 {
        ScalarOrVec3::Scalar(s)
    }
}

impl From<[f32; 3]> for ScalarOrVec3 {
    fn from(v: [f32; 3]) -> ScalarOrVec3 {
        ScalarOrVec3::Vector(v)
    }
}

impl Serialize for ScalarOrVec3 {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            ScalarOrVec3::Scalar(s) => serializer.serialize_f32(*s),
            ScalarOrVec3::Vector(v) => v.serialize(serializer),
        }
    }
}

struct ScalarOrVec3Visitor;

impl<'de> Visitor<'de> for ScalarOrVec3Visitor {
    type Value = ScalarOrVec3;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number or a list of three numbers [x, y, z]")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<ScalarOrVec3, E> {
        Ok(ScalarOrVec3::Scalar(v as f32))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<ScalarOrVec3, E> {
        Ok(ScalarOrVec3::Scalar(v as f32))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<ScalarOrVec3, E> {
        Ok(ScalarOrVec3::Scalar(v as f32))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<ScalarOrVec3, A::Error> {
        let mut v = [0.0f32; 3];
        for (i, slot) in v.iter_mut().enumerate() {
            *slot = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(i, &self))?;
        }
        let mut extra = 0usize;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::invalid_length(3 + extra, &self));
        }
        Ok(ScalarOrVec3::Vector(v))
    }
}

impl<'de> Deserialize<'de> for ScalarOrVec3 {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<ScalarOrVec3, D::Error> {
        deserializer.deserialize_any(ScalarOrVec3Visitor)
    }
}

/// A number shared by every item of a list, or one number per item (the
/// `radius` and `energy` of a `blobs` node's skeletons).
#[derive(Debug, Clone, PartialEq)]
pub enum ScalarOrList {
    /// One number for every item.
    Scalar(f32),
    /// One number per item, in order.
    List(Vec<f32>),
}

impl ScalarOrList {
    /// The value of item `i`; `None` past the end of a list.
    #[must_use]
    pub fn get(&self, i: usize) -> Option<f32> {
        match self {
            ScalarOrList::Scalar(s) => Some(*s),
            ScalarOrList::List(v) => v.get(i).copied(),
        }
    }

    /// A scalar when every value is the same (bit for bit), else a list.
    #[must_use]
    pub fn from_values(values: Vec<f32>) -> ScalarOrList {
        match values.split_first() {
            Some((first, rest)) if rest.iter().all(|v| v.to_bits() == first.to_bits()) => {
                ScalarOrList::Scalar(*first)
            }
            _ => ScalarOrList::List(values),
        }
    }
}

impl From<f32> for ScalarOrList {
    fn from(s: f32) -> ScalarOrList {
        ScalarOrList::Scalar(s)
    }
}

impl Serialize for ScalarOrList {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            ScalarOrList::Scalar(s) => serializer.serialize_f32(*s),
            ScalarOrList::List(v) => v.serialize(serializer),
        }
    }
}

struct ScalarOrListVisitor;

impl<'de> Visitor<'de> for ScalarOrListVisitor {
    type Value = ScalarOrList;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number or a list of numbers (one per skeleton)")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<ScalarOrList, E> {
        Ok(ScalarOrList::Scalar(v as f32))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<ScalarOrList, E> {
        Ok(ScalarOrList::Scalar(v as f32))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<ScalarOrList, E> {
        Ok(ScalarOrList::Scalar(v as f32))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<ScalarOrList, A::Error> {
        let mut v = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 16));
        while let Some(x) = seq.next_element::<f32>()? {
            v.push(x);
        }
        Ok(ScalarOrList::List(v))
    }
}

impl<'de> Deserialize<'de> for ScalarOrList {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<ScalarOrList, D::Error> {
        deserializer.deserialize_any(ScalarOrListVisitor)
    }
}

/// Which coordinate planes a `mirror` node reflects across. Written as a string
/// of axis letters (`"xz"`) or a list (`["x", "z"]`); written back as a string.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MirrorAxes {
    /// Mirror across the yz plane (`f(|x|, y, z)`).
    pub x: bool,
    /// Mirror across the xz plane.
    pub y: bool,
    /// Mirror across the xy plane.
    pub z: bool,
}

impl MirrorAxes {
    /// The axes as a string such as `"xz"`.
    #[must_use]
    pub fn letters(self) -> String {
        [(self.x, 'x'), (self.y, 'y'), (self.z, 'z')]
            .iter()
            .filter(|(on, _)| *on)
            .map(|(_, c)| *c)
            .collect()
    }

    /// Adds the axes named by `letters`; `None` for an unknown letter, a repeated
    /// axis or an empty string.
    fn add_letters(&mut self, letters: &str) -> Option<()> {
        if letters.is_empty() {
            return None;
        }
        for c in letters.chars() {
            let flag = match c.to_ascii_lowercase() {
                'x' => &mut self.x,
                'y' => &mut self.y,
                'z' => &mut self.z,
                _ => return None,
            };
            if *flag {
                return None;
            }
            *flag = true;
        }
        Some(())
    }
}

impl Serialize for MirrorAxes {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.letters())
    }
}

struct MirrorAxesVisitor;

impl<'de> Visitor<'de> for MirrorAxesVisitor {
    type Value = MirrorAxes;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(
            "the axes to mirror, each at most once: a string such as \"xz\" or a list such as [\"x\", \"z\"]",
        )
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<MirrorAxes, E> {
        let mut axes = MirrorAxes::default();
        axes.add_letters(v)
            .ok_or_else(|| E::invalid_value(Unexpected::Str(v), &self))?;
        Ok(axes)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<MirrorAxes, A::Error> {
        let mut axes = MirrorAxes::default();
        let mut any = false;
        while let Some(item) = seq.next_element::<String>()? {
            axes.add_letters(&item)
                .ok_or_else(|| de::Error::invalid_value(Unexpected::Str(&item), &self))?;
            any = true;
        }
        if !any {
            return Err(de::Error::invalid_length(0, &self));
        }
        Ok(axes)
    }
}

impl<'de> Deserialize<'de> for MirrorAxes {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<MirrorAxes, D::Error> {
        deserializer.deserialize_any(MirrorAxesVisitor)
    }
}

/// The fall-off of a `blobs` node's skeletons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BlobFalloff {
    /// `e (1 − d²/R²)³` inside the radius (compact support).
    #[default]
    Cubic,
    /// `e (1 − d²/R²)²` inside the radius (compact support, Wyvill).
    Quartic,
    /// `e / (1 + d²/R²)²` (infinite support).
    Cauchy,
}

impl From<BlobFalloff> for sdfray_shape::Falloff {
    fn from(f: BlobFalloff) -> sdfray_shape::Falloff {
        match f {
            BlobFalloff::Cubic => sdfray_shape::Falloff::Cubic,
            BlobFalloff::Quartic => sdfray_shape::Falloff::Quartic,
            BlobFalloff::Cauchy => sdfray_shape::Falloff::Cauchy,
        }
    }
}

fn is_zero(v: &f32) -> bool {
    *v == 0.0
}

fn linear() -> String {
    "linear".into()
}

#[allow(clippy::ptr_arg)]
fn is_linear(v: &String) -> bool {
    v == "linear"
}

fn minus_z() -> [f32; 3] {
    [0.0, 0.0, -1.0]
}

fn plus_z() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}

fn one() -> f32 {
    1.0
}

fn half() -> f32 {
    0.5
}

#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_false(b: &bool) -> bool {
    !*b
}

fn one_each() -> ScalarOrList {
    ScalarOrList::Scalar(1.0)
}

fn is_one_each(v: &ScalarOrList) -> bool {
    *v == ScalarOrList::Scalar(1.0)
}

fn is_cubic(f: &BlobFalloff) -> bool {
    *f == BlobFalloff::Cubic
}

/// Declares [`ShapeDesc`] with an optional `color` field added to every variant,
/// the per-variant helpers that must list every variant, and the private
/// [`Tag`] and [`Fields`] enums that reading a node goes through.
macro_rules! shape_desc {
    (
        $(
            $(#[$vmeta:meta])*
            $variant:ident = $tag:literal {
                $( $(#[$fmeta:meta])* $field:ident : $ty:ty ),* $(,)?
            }
        )*
    ) => {
        /// One node of the shape tree, tagged by its `type` field
        /// (`{"type": "sphere", "radius": 1}`).
        ///
        /// Every node also takes an optional `color: [r, g, b]` (linear RGB in
        /// [0, 1]) that paints everything under it. Sizes are full extents,
        /// angles are degrees; see the crate documentation for each type.
        /// Unknown fields and types are errors.
        #[derive(Debug, Clone, PartialEq, Serialize)]
        #[serde(tag = "type")]
        pub enum ShapeDesc {
            $(
                $(#[$vmeta])*
                #[serde(rename = $tag)]
                $variant {
                    $( $(#[$fmeta])* $field: $ty, )*
                    /// Optional diffuse colour (linear RGB in [0, 1]) of this subtree.
                    #[serde(default, skip_serializing_if = "Option::is_none")]
                    color: Option<[f32; 3]>,
                },
            )*
        }

        impl ShapeDesc {
            /// Every value of the `type` tag, in declaration order.
            pub const TYPE_NAMES: &'static [&'static str] = &[$($tag),*];

            /// The types that build a graph of other nodes (a description of
            /// that graph writes those nodes): `dilate` is a `round`, `slab`
            /// an intersection of planes, `orient` a rotation,
            /// `circular_array` a union of rotated copies, `text` an outline,
            /// `line` a plane, and the polygon shapes (`regular_polygon`,
            /// `star`, `hexagram`, `cross`, `trapezoid`, `parallelogram`)
            /// polygons.
            pub const EXPANDED: &'static [&'static str] = &[
                "dilate",
                "slab",
                "orient",
                "circular_array",
                "text",
                "line",
                "regular_polygon",
                "star",
                "hexagram",
                "cross",
                "trapezoid",
                "parallelogram",
            ];

            /// The node's `type` tag (`"sphere"`, `"union"`, ...).
            #[must_use]
            pub fn type_name(&self) -> &'static str {
                match self {
                    $( ShapeDesc::$variant { .. } => $tag, )*
                }
            }

            /// The node's `color`, if it has one.
            #[must_use]
            pub fn color(&self) -> Option<[f32; 3]> {
                match self {
                    $( ShapeDesc::$variant { color, .. } => *color, )*
                }
            }

            /// Sets or clears the node's `color`.
            pub fn set_color(&mut self, rgb: Option<[f32; 3]>) {
                match self {
                    $( ShapeDesc::$variant { color, .. } => *color = rgb, )*
                }
            }
        }

        /// The value of a node's `type` field.
        #[derive(Clone, Copy)]
        enum Tag {
            $( $variant, )*
        }

        impl Tag {
            fn name(self) -> &'static str {
                match self {
                    $( Tag::$variant => $tag, )*
                }
            }

            fn from_name(name: &str) -> Option<Tag> {
                match name {
                    $( $tag => Some(Tag::$variant), )*
                    _ => None,
                }
            }
        }

        /// A node's fields other than `type`, read as the variant named by the tag.
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        enum Fields {
            $(
                #[serde(rename = $tag)]
                $variant {
                    $( $(#[$fmeta])* $field: $ty, )*
                    #[serde(default)]
                    color: Option<[f32; 3]>,
                },
            )*
        }

        impl From<Fields> for ShapeDesc {
            fn from(f: Fields) -> ShapeDesc {
                match f {
                    $( Fields::$variant { $($field,)* color } => ShapeDesc::$variant { $($field,)* color }, )*
                }
            }
        }
    };
}

shape_desc! {
    /// A sphere of `radius` around the origin.
    Sphere = "sphere" {
        /// Radius (> 0).
        radius: f32,
    }
    /// An axis-aligned box; `size` is the full extent (a number for a cube).
    Box = "box" {
        /// Full extents (> 0): a number or `[x, y, z]`.
        size: ScalarOrVec3,
    }
    /// A box with edges rounded by `radius` (within the same full extent).
    RoundBox = "round_box" {
        /// Full extents (> 0): a number or `[x, y, z]`.
        size: ScalarOrVec3,
        /// Edge radius, at most half the smallest size.
        radius: f32,
    }
    /// A ring in the xz plane around the y axis.
    Torus = "torus" {
        /// Radius of the ring's centre line.
        major: f32,
        /// Radius of the tube.
        minor: f32,
    }
    /// An arc of a torus opening `angle` degrees, centred on +z.
    CappedTorus = "capped_torus" {
        /// Radius of the ring's centre line.
        major: f32,
        /// Radius of the tube.
        minor: f32,
        /// Full opening in degrees, in (0, 360].
        angle: f32,
    }
    /// A segment from `a` to `b` thickened by `radius`.
    Capsule = "capsule" {
        /// One end.
        a: [f32; 3],
        /// The other end.
        b: [f32; 3],
        /// Radius (> 0).
        radius: f32,
    }
    /// A capped cylinder standing along y.
    Cylinder = "cylinder" {
        /// Radius (> 0).
        radius: f32,
        /// Full height (> 0).
        height: f32,
    }
    /// An endless cylinder along z (fogleman/sdf's `cylinder`).
    InfiniteCylinder = "infinite_cylinder" {
        /// Radius (> 0).
        radius: f32,
    }
    /// A rectangle of full `size` in the xy plane (2D: endless along z).
    Rectangle = "rectangle" {
        /// Full width and height (> 0).
        size: [f32; 2],
    }
    /// A closed polygon through `points` in the xy plane (2D: endless along z).
    Polygon = "polygon" {
        /// The vertices `[x, y]`, in order (3 or more).
        points: Vec<[f32; 2]>,
    }
    /// Closed loops in the xy plane, inside where they wind an odd number
    /// of times: a polygon with holes (2D: endless along z).
    Outline = "outline" {
        /// The loops, each its vertices `[x, y]` in order (3 or more).
        loops: Vec<Vec<[f32; 2]>>,
    }
    /// Quilez's rounded X: the diagonals of the square of side `width`,
    /// thickened by `radius` (2D: endless along z).
    RoundedX = "rounded_x" {
        /// Side of the square whose diagonals the arms follow (> 0).
        width: f32,
        /// Half the arms' thickness (≥ 0).
        radius: f32,
    }
    /// Quilez's vesica: the lens where the circles of `radius` about
    /// `(±distance, 0)` overlap (2D: endless along z).
    Vesica = "vesica" {
        /// Radius of the two circles (> 0).
        radius: f32,
        /// Distance of their centres from the origin (0 ≤ it < radius).
        distance: f32,
    }
    /// fogleman/sdf's rounded rectangle (Quilez's `sdRoundedBox`; 2D:
    /// endless along z).
    RoundedRectangle = "rounded_rectangle" {
        /// Full width and height (> 0).
        size: [f32; 2],
        /// The corners' radius, one number or four clockwise from the top
        /// right (each 0 to half the smaller side).
        radius: ScalarOrList,
    }
    /// Quilez's pie: the sector of a disc opening about +y (2D).
    Pie = "pie" {
        /// Radius of the disc (> 0).
        radius: f32,
        /// Full opening in degrees (0 < it < 360).
        angle: f32,
    }
    /// Quilez's arc: a band about an arc of a circle, round at its ends,
    /// symmetric about +y (2D).
    Arc = "arc" {
        /// Radius of the arc's centre line (> 0).
        radius: f32,
        /// Full width of the band (> 0).
        thickness: f32,
        /// Full span in degrees (0 < it ≤ 360).
        angle: f32,
    }
    /// Quilez's moon: a disc less a disc that crosses it (2D).
    Moon = "moon" {
        /// Radius of the disc about the origin (> 0).
        radius: f32,
        /// Radius of the disc taken away (> 0).
        cut: f32,
        /// Its centre's distance along +x (between |radius − cut| and radius + cut).
        distance: f32,
    }
    /// Quilez's heart, tip down, centred on its box (2D).
    Heart = "heart" {
        /// Full height (> 0).
        height: f32,
    }
    /// Quilez's egg: round below, a smaller cap on top (2D).
    Egg = "egg" {
        /// Radius of the lower half (> 0).
        bottom: f32,
        /// Radius of the cap (0 ≤ it < bottom).
        top: f32,
    }
    /// Quilez's horseshoe: a band about an arc open at the top, with
    /// straight legs on from its ends (2D).
    Horseshoe = "horseshoe" {
        /// Radius of the arc's centre line (> 0).
        radius: f32,
        /// Full opening at the top in degrees (0 < it < 360).
        angle: f32,
        /// Length of each straight leg (≥ 0).
        length: f32,
        /// Full width of the band (> 0).
        thickness: f32,
    }
    /// Quilez's rounded cross: four tips joined by arcs bowed in (2D).
    RoundedCross = "rounded_cross" {
        /// Distance between the tips on the x axis (> 0).
        width: f32,
        /// Distance between the tips on the y axis (> 0).
        height: f32,
    }
    /// Quilez's quadratic Bézier segment, stroked (2D).
    QuadraticBezier = "quadratic_bezier" {
        /// Where the curve starts, `[x, y]`.
        a: [f32; 2],
        /// The control point it is pulled towards, `[x, y]`.
        b: [f32; 2],
        /// Where it ends, `[x, y]`.
        c: [f32; 2],
        /// Full width of the stroke (> 0).
        thickness: f32,
    }
    /// An ellipse about the origin (2D; Quilez's ellipse, exact).
    Ellipse = "ellipse" {
        /// Semi-axes along x and y, `[a, b]` (> 0 each).
        radii: [f32; 2],
    }
    /// The inside of the parabola y = k·x² (2D; Quilez's parabola).
    Parabola = "parabola" {
        /// Its curvature factor (≠ 0; above the curve for k > 0).
        k: f32,
    }
    /// The region between a chord on y = 0 and the parabolic arc over it
    /// (2D; Quilez's parabola segment, closed by its chord).
    ParabolaSegment = "parabola_segment" {
        /// Length of the chord (> 0).
        width: f32,
        /// Height of the arc's top over the chord (> 0).
        height: f32,
    }
    /// A cubic Bézier segment, stroked (2D).
    CubicBezier = "cubic_bezier" {
        /// Where the curve starts, `[x, y]`.
        a: [f32; 2],
        /// The first control point, `[x, y]`.
        b: [f32; 2],
        /// The second control point, `[x, y]`.
        c: [f32; 2],
        /// Where it ends, `[x, y]`.
        d: [f32; 2],
        /// Full width of the stroke (> 0).
        thickness: f32,
    }
    /// A six-pointed star, one point up (2D; a polygon).
    Hexagram = "hexagram" {
        /// Distance of the tips from the centre (> 0).
        radius: f32,
    }
    /// A regular polygon, one side down (2D; a polygon).
    RegularPolygon = "regular_polygon" {
        /// Number of sides (3 to 4096).
        sides: u32,
        /// Inradius: centre to the middle of a side (> 0).
        radius: f32,
    }
    /// A star, one point up (2D; a polygon).
    Star = "star" {
        /// Number of points (2 to 4096).
        points: u32,
        /// Distance of the tips from the centre (> 0).
        outer: f32,
        /// Distance of the corners between the tips (0 < it < outer).
        inner: f32,
    }
    /// A plus sign of two bars (2D; a polygon).
    Cross = "cross" {
        /// Full length of each bar (> 0).
        length: f32,
        /// Full width of each bar (0 < it < length).
        thickness: f32,
    }
    /// An isosceles trapezoid (2D; a polygon).
    Trapezoid = "trapezoid" {
        /// Half-width at y = −height/2 (≥ 0).
        bottom: f32,
        /// Half-width at y = +height/2 (≥ 0; not both 0).
        top: f32,
        /// Full height (> 0).
        height: f32,
    }
    /// A parallelogram (2D; a polygon).
    Parallelogram = "parallelogram" {
        /// Full width of the bottom and top sides (> 0).
        width: f32,
        /// Full height (> 0).
        height: f32,
        /// How far the top side is moved along +x from the bottom one.
        #[serde(default)]
        skew: f32,
    }
    /// fogleman/sdf's 2D `line`: the half-plane on the side `normal` points
    /// to, from the line through `point` (2D: endless along z).
    Line = "line" {
        /// The direction into the solid side, `[x, y]` (non-zero).
        normal: [f32; 2],
        /// A point of the line; default the origin.
        #[serde(default)]
        point: [f32; 2],
    }
    /// A PNG mask as a signed-distance grid, centred on the origin (2D:
    /// endless along z): inside where a pixel's brightness is at least
    /// `threshold`.
    Image = "image" {
        /// The PNG file, relative to the scene file's folder and under it.
        path: String,
        /// World width of the picture (give this or `height`; default
        /// `height` 1).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        width: Option<f32>,
        /// World height of the picture.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        height: Option<f32>,
        /// Brightness (luma times alpha, 0 to 1) from which a pixel is
        /// inside; default 0.5.
        #[serde(default = "half")]
        threshold: f32,
        /// Inside where darker than `threshold` instead (dark ink on white).
        #[serde(default, skip_serializing_if = "is_false")]
        invert: bool,
    }
    /// A string set in a font: its glyphs' outlines, centred on the origin
    /// (2D: endless along z).
    Text = "text" {
        /// The characters; `\n` starts a new line.
        text: String,
        /// A TrueType or OpenType font file, relative to the scene file's
        /// folder; the bundled Inconsolata when left out.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        font: Option<String>,
        /// World units to the em; default 1.
        #[serde(default = "one")]
        size: f32,
        /// Farthest the flattened outline strays from the font's curves;
        /// default size/1000.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tolerance: Option<f32>,
    }
    /// The region between planes across the axes: `x0 < x < x1` and so on
    /// for the bounds given (at least one), smooth by `k` where they meet.
    Slab = "slab" {
        /// Lower x bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        x0: Option<f32>,
        /// Upper x bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        x1: Option<f32>,
        /// Lower y bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y0: Option<f32>,
        /// Upper y bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y1: Option<f32>,
        /// Lower z bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        z0: Option<f32>,
        /// Upper z bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        z1: Option<f32>,
        /// Smoothing radius where planes meet (≥ 0).
        #[serde(default)]
        k: f32,
    }
    /// A capped cone along y: radius `bottom` at y = −height/2, `top` at +height/2.
    Cone = "cone" {
        /// Full height (> 0).
        height: f32,
        /// Radius at the bottom (≥ 0).
        bottom: f32,
        /// Radius at the top (≥ 0).
        top: f32,
    }
    /// The half-space `normal·p − offset < 0`.
    Plane = "plane" {
        /// Outward normal (normalized when built).
        normal: [f32; 3],
        /// Distance of the plane from the origin along `normal`; default 0.
        #[serde(default, skip_serializing_if = "is_zero")]
        offset: f32,
    }
    /// An ellipsoid with semi-axes `radii` (a distance bound, not exact).
    Ellipsoid = "ellipsoid" {
        /// Semi-axes (> 0): a number or `[x, y, z]`.
        radii: ScalarOrVec3,
    }
    /// A regular octahedron.
    Octahedron = "octahedron" {
        /// Distance from the centre to a vertex (> 0).
        size: f32,
    }
    /// A hexagonal prism along y.
    HexPrism = "hex_prism" {
        /// Inradius of the hexagon (> 0).
        radius: f32,
        /// Full height (> 0).
        height: f32,
    }
    /// A triangular prism along y.
    TriPrism = "tri_prism" {
        /// Inradius of the triangle (> 0).
        radius: f32,
        /// Full height (> 0).
        height: f32,
    }
    /// The union of `children`; smooth with radius `k` when `k > 0`.
    Union = "union" {
        /// Smoothing radius (≥ 0); default 0 (sharp).
        #[serde(default, skip_serializing_if = "is_zero")]
        k: f32,
        /// One or more shapes.
        children: Vec<ShapeDesc>,
    }
    /// The intersection of `children` (two or more, folded left); smooth when `k > 0`.
    Intersection = "intersection" {
        /// Smoothing radius (≥ 0); default 0 (sharp).
        #[serde(default, skip_serializing_if = "is_zero")]
        k: f32,
        /// Two or more shapes.
        children: Vec<ShapeDesc>,
    }
    /// The first child minus every later one; smooth when `k > 0`.
    Difference = "difference" {
        /// Smoothing radius (≥ 0); default 0 (sharp).
        #[serde(default, skip_serializing_if = "is_zero")]
        k: f32,
        /// Two or more shapes: the first, then those cut from it.
        children: Vec<ShapeDesc>,
    }
    /// The shape grown by `radius` (rounded edges).
    Round = "round" {
        /// Rounding radius (≥ 0).
        radius: f32,
        /// The shape to round.
        shape: Box<ShapeDesc>,
    }
    /// The cross-section of `shape` at z = 0 extruded to full `height` along z.
    Extrude = "extrude" {
        /// Full height (> 0).
        height: f32,
        /// The 2D shape (or the shape whose section is taken).
        shape: Box<ShapeDesc>,
    }
    /// The cross-section of `shape` at z = 0 turned about the z axis.
    Revolve = "revolve" {
        /// Distance of the section's x = 0 from the axis.
        #[serde(default)]
        offset: f32,
        /// The 2D shape (or the shape whose section is taken).
        shape: Box<ShapeDesc>,
    }
    /// The shape grown by `radius` (`f − radius`; the same as `round`).
    Dilate = "dilate" {
        /// Radius (≥ 0).
        radius: f32,
        /// The shape to grow.
        shape: Box<ShapeDesc>,
    }
    /// The shape shrunk by `radius` (`f + radius`).
    Erode = "erode" {
        /// Radius (≥ 0).
        radius: f32,
        /// The shape to shrink.
        shape: Box<ShapeDesc>,
    }
    /// The shape turned so that its +z axis points along `axis`.
    Orient = "orient" {
        /// Where +z goes (not zero).
        axis: [f32; 3],
        /// The shape to turn.
        shape: Box<ShapeDesc>,
    }
    /// `count` copies of the shape moved `offset` along +x and turned about
    /// z by multiples of 360°/`count`.
    CircularArray = "circular_array" {
        /// Copies (1 to 4096).
        count: u32,
        /// Distance from the z axis.
        #[serde(default)]
        offset: f32,
        /// The shape to copy.
        shape: Box<ShapeDesc>,
    }
    /// A shell of `thickness` around the surface.
    Onion = "onion" {
        /// Shell thickness (> 0).
        thickness: f32,
        /// The shape to hollow.
        shape: Box<ShapeDesc>,
    }
    /// The shape stretched by `amount` (full extents added per axis).
    Elongate = "elongate" {
        /// Added extents (≥ 0): a number or `[x, y, z]`.
        amount: ScalarOrVec3,
        /// The shape to stretch.
        shape: Box<ShapeDesc>,
    }
    /// The shape moved by `offset`.
    Translate = "translate" {
        /// Displacement `[x, y, z]`.
        offset: [f32; 3],
        /// The shape to move.
        shape: Box<ShapeDesc>,
    }
    /// The shape rotated: give `axis` and `degrees`, or `euler`.
    Rotate = "rotate" {
        /// Rotation axis (with `degrees`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        axis: Option<[f32; 3]>,
        /// Rotation angle about `axis`, in degrees.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        degrees: Option<f32>,
        /// Euler angles `[x, y, z]` in degrees, applied about x, then y, then z.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        euler: Option<[f32; 3]>,
        /// The shape to rotate.
        shape: Box<ShapeDesc>,
    }
    /// The shape scaled: a number is an exact uniform scale, `[x, y, z]` a
    /// non-uniform one (a bound).
    Scale = "scale" {
        /// Scale factor(s) (> 0).
        factor: ScalarOrVec3,
        /// The shape to scale.
        shape: Box<ShapeDesc>,
    }
    /// The shape mirrored across the planes of `axes` (`"x"` gives `f(|x|, y, z)`).
    Mirror = "mirror" {
        /// `"xz"` or `["x", "z"]`.
        axes: MirrorAxes,
        /// The shape to mirror.
        shape: Box<ShapeDesc>,
    }
    /// The shape repeated with `period` per axis (0 leaves an axis alone),
    /// forever or limited to `−count..=count` copies per axis.
    Repeat = "repeat" {
        /// Spacing (≥ 0, one axis > 0): a number or `[x, y, z]`.
        period: ScalarOrVec3,
        /// Copies on each side of the original, per axis; infinite when absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        count: Option<[u32; 3]>,
        /// Cells around its own that each point also evaluates (0 to 3):
        /// children reaching into neighbouring cells stay whole.
        #[serde(default, skip_serializing_if = "is_no_padding")]
        padding: u32,
        /// The shape to repeat.
        shape: Box<ShapeDesc>,
    }
    /// A twist about y by `rate` degrees per unit of y.
    Twist = "twist" {
        /// Degrees per unit of y.
        rate: f32,
        /// The shape to twist (finite bounds).
        shape: Box<ShapeDesc>,
    }
    /// A bend of the xy plane: rotation about z by `rate` degrees per unit of x.
    Bend = "bend" {
        /// Degrees per unit of x.
        rate: f32,
        /// The shape to bend (finite bounds).
        shape: Box<ShapeDesc>,
    }
    /// The xz cross-section scaled by `1 + rate·y`.
    Taper = "taper" {
        /// Scale change per unit of y.
        rate: f32,
        /// The shape to taper (finite bounds).
        shape: Box<ShapeDesc>,
    }
    /// `shape + clamp(by, −amplitude, amplitude)`.
    Displace = "displace" {
        /// Largest displacement (≥ 0).
        amplitude: f32,
        /// Declared Lipschitz bound of `by`; `by`'s own bound when absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lipschitz: Option<f32>,
        /// The shape to displace.
        shape: Box<ShapeDesc>,
        /// The displacement field (any node, typically an `expr`).
        by: Box<ShapeDesc>,
    }
    /// Soft objects: point and segment skeletons summed into a density,
    /// `f = threshold − Σ g(distance)`.
    Blobs = "blobs" {
        /// Point skeletons `[[x, y, z], ...]`.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        points: Vec<[f32; 3]>,
        /// Segment skeletons `[[[ax, ay, az], [bx, by, bz]], ...]`.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        segments: Vec<[[f32; 3]; 2]>,
        /// Radius of influence (> 0): one number for every skeleton, or a
        /// list with one per skeleton (points first, then segments).
        radius: ScalarOrList,
        /// Energy: one number or one per skeleton, like `radius`; default 1.
        #[serde(default = "one_each", skip_serializing_if = "is_one_each")]
        energy: ScalarOrList,
        /// Density of the surface.
        threshold: f32,
        /// `"cubic"` (default), `"quartic"` or `"cauchy"`.
        #[serde(default, skip_serializing_if = "is_cubic")]
        falloff: BlobFalloff,
    }
    /// An implicit expression over x, y, z, e.g. `"sqrt(x*x + y*y + z*z) - 1"`.
    Expr = "expr" {
        /// The formula (see `sdfray_shape::expr`).
        expr: String,
    }
    /// A model in Matt Keeter's `.vm` clause format.
    /// fogleman/sdf's `bend_linear`: points along `p0 → p1` moved by
    /// `v·e(t)` (none before `p0`, all of `v` past `p1`).
    BendLinear = "bend_linear" {
        /// Where the bend starts.
        p0: [f32; 3],
        /// Where it ends (not `p0`).
        p1: [f32; 3],
        /// The full displacement.
        v: [f32; 3],
        /// Easing curve name (`linear`, `in_quad`, ... `in_out_square`).
        #[serde(default = "linear", skip_serializing_if = "is_linear")]
        ease: String,
        /// The shape to bend.
        shape: Box<ShapeDesc>,
    }
    /// fogleman/sdf's `bend_radial`: points raised by `dz·e(t)`, `t` from 0
    /// at distance `r0` from the z axis to 1 at `r1`.
    BendRadial = "bend_radial" {
        /// Where the bend starts (distance from the z axis).
        r0: f32,
        /// Where it ends (not `r0`).
        r1: f32,
        /// The full rise along z.
        dz: f32,
        /// Easing curve name.
        #[serde(default = "linear", skip_serializing_if = "is_linear")]
        ease: String,
        /// The shape to bend.
        shape: Box<ShapeDesc>,
    }
    /// fogleman/sdf's `wrap_around`: the band `x0 ≤ x ≤ x1` wrapped once
    /// around the z axis (a field without a Lipschitz bound).
    WrapAround = "wrap_around" {
        /// Where the band starts.
        x0: f32,
        /// Where it ends (not `x0`).
        x1: f32,
        /// Radius of the wrap; default `|x1 − x0|/2π` (lengths kept there).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        r: Option<f32>,
        /// Easing curve name.
        #[serde(default = "linear", skip_serializing_if = "is_linear")]
        ease: String,
        /// The shape to wrap.
        shape: Box<ShapeDesc>,
    }
    /// fogleman/sdf's `transition_linear`: the first child before `p0`, the
    /// second past `p1`, blended by `e(t)` between.
    TransitionLinear = "transition_linear" {
        /// Where the first child ends; default `[0, 0, -1]`.
        #[serde(default = "minus_z")]
        p0: [f32; 3],
        /// Where the second begins; default `[0, 0, 1]`.
        #[serde(default = "plus_z")]
        p1: [f32; 3],
        /// Easing curve name.
        #[serde(default = "linear", skip_serializing_if = "is_linear")]
        ease: String,
        /// Two shapes: from, to.
        children: Vec<ShapeDesc>,
    }
    /// fogleman/sdf's `transition_radial`: the first child within `r0` of
    /// the z axis, the second beyond `r1`, blended by `e(t)` between.
    TransitionRadial = "transition_radial" {
        /// Where the first child ends; default 0.
        #[serde(default)]
        r0: f32,
        /// Where the second begins; default 1.
        #[serde(default = "one")]
        r1: f32,
        /// Easing curve name.
        #[serde(default = "linear", skip_serializing_if = "is_linear")]
        ease: String,
        /// Two shapes: from, to.
        children: Vec<ShapeDesc>,
    }
    /// A model in Matt Keeter's `.vm` clause format.
    Vm = "vm" {
        /// The `.vm` file, relative to the scene file's folder.
        path: String,
    }
}

/// For `skip_serializing_if`: a repeat without padding does not write it.
#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_no_padding(v: &u32) -> bool {
    *v == 0
}

impl ShapeDesc {
    /// The child nodes, in order (`children`, then `shape`, then `by`).
    #[must_use]
    pub fn children(&self) -> Vec<&ShapeDesc> {
        match self {
            ShapeDesc::Union { children, .. }
            | ShapeDesc::Intersection { children, .. }
            | ShapeDesc::Difference { children, .. }
            | ShapeDesc::TransitionLinear { children, .. }
            | ShapeDesc::TransitionRadial { children, .. } => children.iter().collect(),
            ShapeDesc::Round { shape, .. }
            | ShapeDesc::Dilate { shape, .. }
            | ShapeDesc::Extrude { shape, .. }
            | ShapeDesc::Revolve { shape, .. }
            | ShapeDesc::Erode { shape, .. }
            | ShapeDesc::Orient { shape, .. }
            | ShapeDesc::CircularArray { shape, .. }
            | ShapeDesc::Onion { shape, .. }
            | ShapeDesc::Elongate { shape, .. }
            | ShapeDesc::Translate { shape, .. }
            | ShapeDesc::Rotate { shape, .. }
            | ShapeDesc::Scale { shape, .. }
            | ShapeDesc::Mirror { shape, .. }
            | ShapeDesc::Repeat { shape, .. }
            | ShapeDesc::Twist { shape, .. }
            | ShapeDesc::Bend { shape, .. }
            | ShapeDesc::BendLinear { shape, .. }
            | ShapeDesc::BendRadial { shape, .. }
            | ShapeDesc::WrapAround { shape, .. }
            | ShapeDesc::Taper { shape, .. } => vec![shape],
            ShapeDesc::Displace { shape, by, .. } => vec![shape, by],
            ShapeDesc::Sphere { .. }
            | ShapeDesc::Box { .. }
            | ShapeDesc::RoundBox { .. }
            | ShapeDesc::Torus { .. }
            | ShapeDesc::CappedTorus { .. }
            | ShapeDesc::Capsule { .. }
            | ShapeDesc::Cylinder { .. }
            | ShapeDesc::Cone { .. }
            | ShapeDesc::Plane { .. }
            | ShapeDesc::Ellipsoid { .. }
            | ShapeDesc::Octahedron { .. }
            | ShapeDesc::HexPrism { .. }
            | ShapeDesc::TriPrism { .. }
            | ShapeDesc::InfiniteCylinder { .. }
            | ShapeDesc::Rectangle { .. }
            | ShapeDesc::Polygon { .. }
            | ShapeDesc::Outline { .. }
            | ShapeDesc::Text { .. }
            | ShapeDesc::Image { .. }
            | ShapeDesc::RoundedX { .. }
            | ShapeDesc::Vesica { .. }
            | ShapeDesc::RoundedRectangle { .. }
            | ShapeDesc::Pie { .. }
            | ShapeDesc::Arc { .. }
            | ShapeDesc::Moon { .. }
            | ShapeDesc::Heart { .. }
            | ShapeDesc::Egg { .. }
            | ShapeDesc::Horseshoe { .. }
            | ShapeDesc::RoundedCross { .. }
            | ShapeDesc::QuadraticBezier { .. }
            | ShapeDesc::Ellipse { .. }
            | ShapeDesc::Parabola { .. }
            | ShapeDesc::ParabolaSegment { .. }
            | ShapeDesc::CubicBezier { .. }
            | ShapeDesc::Hexagram { .. }
            | ShapeDesc::RegularPolygon { .. }
            | ShapeDesc::Star { .. }
            | ShapeDesc::Cross { .. }
            | ShapeDesc::Trapezoid { .. }
            | ShapeDesc::Parallelogram { .. }
            | ShapeDesc::Line { .. }
            | ShapeDesc::Slab { .. }
            | ShapeDesc::Blobs { .. }
            | ShapeDesc::Expr { .. }
            | ShapeDesc::Vm { .. } => vec![],
        }
    }

    /// Levels of the tree under and including this node (a leaf has depth 1).
    /// Computed without recursion, so any tree can be measured.
    #[must_use]
    pub fn depth(&self) -> usize {
        let mut deepest = 0;
        let mut stack = vec![(self, 1usize)];
        while let Some((node, depth)) = stack.pop() {
            deepest = deepest.max(depth);
            stack.extend(node.children().into_iter().map(|c| (c, depth + 1)));
        }
        deepest
    }

    /// Number of nodes in the tree (each written node counted once).
    #[must_use]
    pub fn node_count(&self) -> usize {
        let mut count = 0;
        let mut stack = vec![self];
        while let Some(node) = stack.pop() {
            count += 1;
            stack.extend(node.children());
        }
        count
    }
}

// ---- reading a node ----
//
// serde's derived internally tagged enums buffer the whole node before reading
// it, which loses the position of errors inside it (TOML then reports line 1).
// A node whose `type` comes first (the usual way to write one, and the way this
// crate writes them) is instead read straight from the parser, so errors point
// at the offending key or value. A node whose `type` comes later is buffered.

impl<'de> Deserialize<'de> for ShapeDesc {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<ShapeDesc, D::Error> {
        deserializer.deserialize_map(NodeVisitor)
    }
}

impl<'de> Deserialize<'de> for Tag {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Tag, D::Error> {
        deserializer.deserialize_str(TagVisitor)
    }
}

struct TagVisitor;

impl<'de> Visitor<'de> for TagVisitor {
    type Value = Tag;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("the name of a shape type, such as \"sphere\"")
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Tag, E> {
        Tag::from_name(v).ok_or_else(|| E::unknown_variant(v, ShapeDesc::TYPE_NAMES))
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = ShapeDesc;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a shape node: a table/object with a `type` field")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<ShapeDesc, A::Error> {
        let Some(first) = map.next_key::<String>()? else {
            return Err(de::Error::missing_field("type"));
        };
        if first == "type" {
            let tag: Tag = map.next_value()?;
            return Fields::deserialize(TaggedMap { tag, map }).map(ShapeDesc::from);
        }
        // `type` comes later: buffer the node.
        let mut entries = serde_json::Map::new();
        entries.insert(first, map.next_value()?);
        while let Some(key) = map.next_key::<String>()? {
            if entries.contains_key(&key) {
                return Err(de::Error::custom(format_args!("duplicate field `{key}`")));
            }
            let value = map.next_value()?;
            entries.insert(key, value);
        }
        let tag = entries
            .remove("type")
            .ok_or_else(|| de::Error::missing_field("type"))?;
        let tag = Tag::deserialize(tag).map_err(de::Error::custom)?;
        Fields::deserialize(TaggedMap {
            tag,
            map: BufferedMap::<A::Error> {
                entries: entries.into_iter(),
                value: None,
                error: std::marker::PhantomData,
            },
        })
        .map(ShapeDesc::from)
    }
}

/// The rest of a node's map after its `type`, presented to [`Fields`] as the
/// variant named by the tag.
struct TaggedMap<A> {
    tag: Tag,
    map: A,
}

impl<'de, A: MapAccess<'de>> Deserializer<'de> for TaggedMap<A> {
    type Error = A::Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, A::Error> {
        visitor.visit_enum(self)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf option unit unit_struct newtype_struct seq tuple
        tuple_struct map struct enum identifier ignored_any
    }
}

impl<'de, A: MapAccess<'de>> EnumAccess<'de> for TaggedMap<A> {
    type Error = A::Error;
    type Variant = RestOfMap<A>;

    fn variant_seed<V: DeserializeSeed<'de>>(
        self,
        seed: V,
    ) -> Result<(V::Value, RestOfMap<A>), A::Error> {
        let name: de::value::StrDeserializer<A::Error> = self.tag.name().into_deserializer();
        Ok((seed.deserialize(name)?, RestOfMap(self.map)))
    }
}

struct RestOfMap<A>(A);

impl<'de, A: MapAccess<'de>> VariantAccess<'de> for RestOfMap<A> {
    type Error = A::Error;

    fn unit_variant(self) -> Result<(), A::Error> {
        Err(de::Error::custom("a shape node has fields"))
    }

    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, _seed: T) -> Result<T::Value, A::Error> {
        Err(de::Error::custom("a shape node has fields"))
    }

    fn tuple_variant<V: Visitor<'de>>(
        self,
        _len: usize,
        _visitor: V,
    ) -> Result<V::Value, A::Error> {
        Err(de::Error::custom("a shape node has fields"))
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, A::Error> {
        visitor.visit_map(self.0)
    }
}

/// A buffered node's entries, read with the outer parser's error type.
struct BufferedMap<E> {
    entries: serde_json::map::IntoIter,
    value: Option<serde_json::Value>,
    error: std::marker::PhantomData<E>,
}

impl<'de, E: de::Error> MapAccess<'de> for BufferedMap<E> {
    type Error = E;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, E> {
        match self.entries.next() {
            Some((key, value)) => {
                self.value = Some(value);
                let key: de::value::StringDeserializer<E> = key.into_deserializer();
                seed.deserialize(key).map(Some)
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, E> {
        let value = self
            .value
            .take()
            .ok_or_else(|| E::custom("a value was read before its key"))?;
        seed.deserialize(value).map_err(E::custom)
    }
}
