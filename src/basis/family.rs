//! The five basis families, their runtime names ([`BasisKind`]) and the [`Basis`] trait.

use std::fmt;
use std::str::FromStr;

use super::{Coefficient, rect, triangle};

/// The two element domains a basis is defined on (`docs/MATH.md` "Element frames").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Domain {
    /// The rectangle (s, t) ∈ [−1, 1]² of a cluster element's oriented box.
    Rectangle,
    /// The reference triangle u, v ≥ 0, u + v ≤ 1 of a sub-face element (the affine
    /// barycentric map of its input triangle: corner p0 at (0, 0), p1 at (1, 0), p2 at (0, 1)).
    Triangle,
}

/// The names of the five families, for choosing one at run time (`--radiosity-basis`,
/// `--irradiance-basis`). Ordered so that each family's span contains the spans of those
/// before it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BasisKind {
    /// {1}: one coefficient.
    Constant,
    /// {1, s, t}: the non-product linear basis, three coefficients.
    Linear,
    /// {1, s, t, st}: four coefficients.
    Bilinear,
    /// Total degree 2 {1, s, t, st, s², t²}: six coefficients.
    Quadratic,
    /// Total degree 3 {…, s²t, st², s³, t³}: ten coefficients.
    Cubic,
}

impl BasisKind {
    /// The five families in prefix order.
    pub const ALL: [BasisKind; 5] = [
        BasisKind::Constant,
        BasisKind::Linear,
        BasisKind::Bilinear,
        BasisKind::Quadratic,
        BasisKind::Cubic,
    ];

    /// The number of basis functions N (1, 3, 4, 6, 10): N_b or N_e in the memory formula
    /// of report §4.
    pub const fn coefficient_count(self) -> usize {
        match self {
            BasisKind::Constant => 1,
            BasisKind::Linear => 3,
            BasisKind::Bilinear => 4,
            BasisKind::Quadratic => 6,
            BasisKind::Cubic => 10,
        }
    }

    /// The total degree of the family's polynomials (bilinear: 2, for its st term).
    pub const fn degree(self) -> u32 {
        match self {
            BasisKind::Constant => 0,
            BasisKind::Linear => 1,
            BasisKind::Bilinear | BasisKind::Quadratic => 2,
            BasisKind::Cubic => 3,
        }
    }

    /// The lowercase name used on the command line and in [`BasisPair`](super::BasisPair)
    /// names.
    pub const fn name(self) -> &'static str {
        match self {
            BasisKind::Constant => "constant",
            BasisKind::Linear => "linear",
            BasisKind::Bilinear => "bilinear",
            BasisKind::Quadratic => "quadratic",
            BasisKind::Cubic => "cubic",
        }
    }

    /// True when every function of `other` lies in the span of `self`. Because the
    /// families are prefixes of one monomial sequence this is the order of the enum.
    pub fn contains(self, other: BasisKind) -> bool {
        other <= self
    }

    /// Calls `visitor` with the marker type of this family: the one place that turns a
    /// runtime family name into a type, for code generic over a single basis.
    pub fn dispatch<V: BasisVisitor>(self, visitor: V) -> V::Output {
        match self {
            BasisKind::Constant => visitor.visit::<Constant>(),
            BasisKind::Linear => visitor.visit::<Linear>(),
            BasisKind::Bilinear => visitor.visit::<Bilinear>(),
            BasisKind::Quadratic => visitor.visit::<Quadratic>(),
            BasisKind::Cubic => visitor.visit::<Cubic>(),
        }
    }
}

impl fmt::Display for BasisKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A basis family name that is not one of the five.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown basis `{0}`: expected constant, linear, bilinear, quadratic or cubic")]
pub struct UnknownBasis(pub String);

impl FromStr for BasisKind {
    type Err = UnknownBasis;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        BasisKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownBasis(s.to_string()))
    }
}

/// Code generic over one basis family, called through [`BasisKind::dispatch`].
pub trait BasisVisitor {
    /// What the visit returns.
    type Output;
    /// Runs with `B` the family named by the [`BasisKind`].
    fn visit<B: Basis>(self) -> Self::Output;
}

/// What an element of [`Basis::Array`] must be: plain, copyable data.
pub trait ArrayItem: Copy + Default + Send + Sync + fmt::Debug + 'static {}

impl<T: Copy + Default + Send + Sync + fmt::Debug + 'static> ArrayItem for T {}

/// A family of N orthonormal polynomial basis functions Φ_0 … Φ_{N−1} on both element
/// domains (report §3.2; `docs/MATH.md` "Bases").
///
/// The functions are the monomials 1, s, t, st, s², t², s²t, st², s³, t³ (in that order, the
/// first N of them) orthonormalised by Gram–Schmidt, so every family is a prefix of the
/// larger ones and a radiosity basis R ⊆ E shares its functions with the first N_b of E.
/// On the rectangle that gives the Legendre products Φ = √((2a+1)(2b+1)) P_a(s) P_b(t) with
/// ∫∫ Φ_α Φ_β ds dt / 4 = δ_αβ; on the reference triangle the inner product is
/// ⟨f, g⟩ = ∫_T f g dA / |T|. With that normalisation the denominator ∫ Φ² dA of (3.9) is
/// the element's area.
pub trait Basis: Copy + Default + Send + Sync + fmt::Debug + 'static {
    /// The number of basis functions (coefficients per scalar field).
    const N: usize;
    /// The total polynomial degree of the family.
    const DEGREE: u32;
    /// The runtime name of the family.
    const KIND: BasisKind;
    /// Gauss–Legendre points per direction that integrate every product Φ_α Φ_β (and
    /// Φ_α times Φ_β composed with an affine map) exactly: DEGREE + 1. On the rectangle a
    /// product has degree ≤ 2·DEGREE per axis and n points are exact to 2n − 1; on the
    /// triangle the collapsed rule of n points is exact to total degree 2n − 2.
    const CUBATURE_ORDER: usize;

    /// An array of N items, one per basis function: `[T; N]` (Rust 1.95 rejects
    /// `[T; Self::N]` in generic code, `docs/MATH.md` "Bases"). `Array<Rgb>` holds RGB
    /// radiosity coefficients, `Array<RgbVector>` vector irradiance coefficients,
    /// `Array<Array<f32>>` an N × N push-pull matrix.
    type Array<T: ArrayItem>: ArrayItem + AsRef<[T]> + AsMut<[T]>;

    /// The scalar coefficient array `[f32; N]` (the same type as `Array<f32>`).
    type Coeffs: Copy
        + Default
        + AsRef<[f32]>
        + AsMut<[f32]>
        + Send
        + Sync
        + fmt::Debug
        + 'static
        + From<Self::Array<f32>>
        + Into<Self::Array<f32>>;

    /// All N functions at (s, t) of the rectangle [−1, 1]² (any point: the polynomials
    /// extend beyond the domain, as they must for a tilted child's projection).
    fn rect(s: f64, t: f64) -> Self::Array<f64>;

    /// All N functions at (u, v) of the reference triangle.
    fn triangle(u: f64, v: f64) -> Self::Array<f64>;

    /// All N functions at `p` of `domain`.
    #[inline]
    fn eval(domain: Domain, p: [f64; 2]) -> Self::Array<f64> {
        match domain {
            Domain::Rectangle => Self::rect(p[0], p[1]),
            Domain::Triangle => Self::triangle(p[0], p[1]),
        }
    }

    /// The value Σ_α c_α Φ_α(p) of stored coefficients (RGB radiosity, vector
    /// irradiance, …) at `p` of `domain`: what display evaluates at each vertex or pixel.
    fn evaluate<T: Coefficient>(domain: Domain, c: &Self::Array<T>, p: [f64; 2]) -> T {
        let phi = Self::eval(domain, p);
        let mut sum = T::default();
        for (c, phi) in c.as_ref().iter().zip(phi.as_ref()) {
            sum.add_scaled(*phi as f32, c);
        }
        sum
    }

    /// The value Σ_α c_α Φ_α(p) of the function with f64 coefficients `c` at `p` of
    /// `domain`, accumulated in f64.
    fn value(domain: Domain, c: &Self::Array<f64>, p: [f64; 2]) -> f64 {
        let phi = Self::eval(domain, p);
        c.as_ref()
            .iter()
            .zip(phi.as_ref())
            .map(|(c, phi)| c * phi)
            .sum()
    }
}

macro_rules! family {
    ($(#[$doc:meta])* $ty:ident, $kind:ident, $n:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
        pub struct $ty;

        impl Basis for $ty {
            const N: usize = $n;
            const DEGREE: u32 = BasisKind::$kind.degree();
            const KIND: BasisKind = BasisKind::$kind;
            const CUBATURE_ORDER: usize = BasisKind::$kind.degree() as usize + 1;
            type Array<T: ArrayItem> = [T; $n];
            type Coeffs = [f32; $n];

            #[inline]
            fn rect(s: f64, t: f64) -> [f64; $n] {
                rect::legendre_prefix::<$n>(s, t)
            }

            #[inline]
            fn triangle(u: f64, v: f64) -> [f64; $n] {
                triangle::orthonormal_prefix::<$n>(u, v)
            }
        }

        // The marker's N must match its runtime name's count.
        const _: () = assert!($n == BasisKind::$kind.coefficient_count());
    };
}

family!(
    /// The constant basis {1} (N = 1): Willmott's face cluster radiosity.
    Constant, Constant, 1
);
family!(
    /// The non-product linear basis {1, s, t} (N = 3), the report's choice for irradiance
    /// with constant radiosity.
    Linear, Linear, 3
);
family!(
    /// The bilinear basis {1, s, t, st} (N = 4). Not closed under rotation: on a rotated
    /// child, push-pull is a projection, not an identity.
    Bilinear, Bilinear, 4
);
family!(
    /// The complete quadratic basis, total degree 2 (N = 6).
    Quadratic, Quadratic, 6
);
family!(
    /// The complete cubic basis, total degree 3 (N = 10).
    Cubic, Cubic, 10
);
