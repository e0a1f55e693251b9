//! Valid (radiosity, irradiance) pairs: the [`SubBasis`] relation checked by the compiler,
//! the runtime [`BasisPair`] and the one dispatch from a pair to generic code.

use std::fmt;
use std::str::FromStr;

use super::UnknownBasis;
use super::{ArrayItem, Basis, BasisKind, Bilinear, Constant, Cubic, Linear, Quadratic};

/// `Self` is a radiosity basis R whose span lies in the irradiance basis E's
/// (report §3.3.4: one N_e² push-pull matrix serves both, the radiosity one being its
/// leading N_b × N_b block). Implemented for exactly the 15 valid pairs, so generic code
/// bounded by `R: SubBasis<E>` does not compile for an invalid one:
///
/// ```compile_fail
/// use hofcr::basis::{Basis, Constant, Linear, SubBasis};
/// fn solve<R: SubBasis<E>, E: Basis>() {}
/// // A linear radiosity does not fit in a constant irradiance basis.
/// solve::<Linear, Constant>();
/// ```
///
/// ```
/// use hofcr::basis::{Basis, Constant, Linear, SubBasis};
/// fn solve<R: SubBasis<E>, E: Basis>() -> usize { E::N - R::N }
/// assert_eq!(solve::<Constant, Linear>(), 2);
/// ```
pub trait SubBasis<E: Basis>: Basis {
    /// The first N_b coefficients of an E-array: the R part of an E function (exact when the
    /// function lies in R's span, the orthogonal projection onto it otherwise).
    fn restrict<T: ArrayItem>(e: &E::Array<T>) -> Self::Array<T> {
        let mut r = Self::Array::<T>::default();
        for (r, e) in r.as_mut().iter_mut().zip(e.as_ref()) {
            *r = *e;
        }
        r
    }

    /// The E-array of an R function: its coefficients followed by zeros.
    fn extend<T: ArrayItem>(r: &Self::Array<T>) -> E::Array<T> {
        let mut e = E::Array::<T>::default();
        for (e, r) in e.as_mut().iter_mut().zip(r.as_ref()) {
            *e = *r;
        }
        e
    }
}

/// A (radiosity, irradiance) pair that is not valid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "invalid basis pair {radiosity}/{irradiance}: the radiosity basis must lie in the span of \
     the irradiance basis, and {radiosity} ({} functions) is not contained in {irradiance} \
     ({} functions)",
    radiosity.coefficient_count(),
    irradiance.coefficient_count()
)]
pub struct InvalidPair {
    /// The radiosity basis asked for.
    pub radiosity: BasisKind,
    /// The irradiance basis asked for.
    pub irradiance: BasisKind,
}

/// Why a `radiosity/irradiance` string is not a pair.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ParsePairError {
    /// No `/` between the two names.
    #[error("basis pair `{0}` is not of the form radiosity/irradiance (e.g. constant/linear)")]
    Syntax(String),
    /// One of the names is not a basis.
    #[error(transparent)]
    Unknown(#[from] UnknownBasis),
    /// Both names are bases but the pair is not valid.
    #[error(transparent)]
    Invalid(#[from] InvalidPair),
}

/// Code generic over a valid pair, called through [`BasisPair::dispatch`].
pub trait PairVisitor {
    /// What the visit returns.
    type Output;
    /// Runs with the pair's radiosity basis `R` and irradiance basis `E`.
    fn visit<R: SubBasis<E>, E: Basis>(self) -> Self::Output;
}

/// Generates, from one table, the [`SubBasis`] impls, the [`BasisPair`] enum and its
/// conversions, so that the 15-way match lives in this macro only.
macro_rules! pairs {
    ($(($variant:ident, $r:ident, $e:ident)),* $(,)?) => {
        $(
            impl SubBasis<$e> for $r {}
            // R is a prefix of E: the leading-block indexing of push-pull relies on it.
            const _: () = assert!(<$r as Basis>::N <= <$e as Basis>::N);
        )*

        /// The 15 valid (radiosity, irradiance) pairs, chosen at run time. Written and
        /// parsed as `radiosity/irradiance`, e.g. `constant/linear`.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum BasisPair {
            $(
                #[doc = concat!("Radiosity `", stringify!($r), "`, irradiance `", stringify!($e), "`.")]
                $variant,
            )*
        }

        impl BasisPair {
            /// Every valid pair, ordered by radiosity then irradiance basis.
            pub const ALL: [BasisPair; 15] = [$(BasisPair::$variant),*];

            /// The radiosity basis.
            pub const fn radiosity(self) -> BasisKind {
                match self { $(BasisPair::$variant => <$r as Basis>::KIND),* }
            }

            /// The irradiance basis.
            pub const fn irradiance(self) -> BasisKind {
                match self { $(BasisPair::$variant => <$e as Basis>::KIND),* }
            }

            /// Calls `visitor` with the pair's types: the single place where a runtime pair
            /// becomes a monomorphised `R: SubBasis<E>`.
            pub fn dispatch<V: PairVisitor>(self, visitor: V) -> V::Output {
                match self { $(BasisPair::$variant => visitor.visit::<$r, $e>()),* }
            }
        }
    };
}

pairs! {
    (ConstantConstant, Constant, Constant),
    (ConstantLinear, Constant, Linear),
    (ConstantBilinear, Constant, Bilinear),
    (ConstantQuadratic, Constant, Quadratic),
    (ConstantCubic, Constant, Cubic),
    (LinearLinear, Linear, Linear),
    (LinearBilinear, Linear, Bilinear),
    (LinearQuadratic, Linear, Quadratic),
    (LinearCubic, Linear, Cubic),
    (BilinearBilinear, Bilinear, Bilinear),
    (BilinearQuadratic, Bilinear, Quadratic),
    (BilinearCubic, Bilinear, Cubic),
    (QuadraticQuadratic, Quadratic, Quadratic),
    (QuadraticCubic, Quadratic, Cubic),
    (CubicCubic, Cubic, Cubic),
}

impl BasisPair {
    /// The pair (radiosity, irradiance), or why it is invalid (R's span must lie in E's).
    pub fn new(radiosity: BasisKind, irradiance: BasisKind) -> Result<BasisPair, InvalidPair> {
        BasisPair::ALL
            .into_iter()
            .find(|p| p.radiosity() == radiosity && p.irradiance() == irradiance)
            .ok_or(InvalidPair {
                radiosity,
                irradiance,
            })
    }

    /// N_b, the radiosity coefficient count.
    pub const fn radiosity_count(self) -> usize {
        self.radiosity().coefficient_count()
    }

    /// N_e, the irradiance coefficient count.
    pub const fn irradiance_count(self) -> usize {
        self.irradiance().coefficient_count()
    }
}

impl Default for BasisPair {
    /// The command line's default, constant/linear (`docs/CLI.md`; report §3.4's minimum
    /// storage choice for smooth results).
    fn default() -> Self {
        BasisPair::ConstantLinear
    }
}

impl fmt::Display for BasisPair {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.radiosity(), self.irradiance())
    }
}

impl FromStr for BasisPair {
    type Err = ParsePairError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (r, e) = s
            .split_once('/')
            .ok_or_else(|| ParsePairError::Syntax(s.to_string()))?;
        Ok(BasisPair::new(r.parse()?, e.parse()?)?)
    }
}
