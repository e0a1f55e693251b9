//! [`leaf_spreads`]: how much an element's mean radiosity hides, the spread S of the constant
//! coefficient B_0 over its leaves, which the oracle bounds (`docs/MATH.md` "Oracle").

use crate::rgb::Rgb;
use std::ops::Range;

/// S = (max − min) / 2 of B_0 over the leaves below each of `n` elements stored so that
/// children follow their parents (a snapshot, the gathering arena): `children(id)` their ids
/// (empty for a leaf), `b0(id)` the constant coefficient. One backward pass.
pub(crate) fn leaf_spreads(
    n: usize,
    children: impl Fn(usize) -> Range<usize>,
    b0: impl Fn(usize) -> Rgb,
) -> Vec<Rgb> {
    let mut range: Vec<[[f32; 3]; 2]> = vec![[[0.0; 3]; 2]; n];
    for id in (0..n).rev() {
        let kids = children(id);
        range[id] = if kids.is_empty() {
            let b = b0(id).0;
            [b, b]
        } else {
            kids.fold(
                [[f32::INFINITY; 3], [f32::NEG_INFINITY; 3]],
                |[lo, hi], c| {
                    let [cl, ch] = range[c];
                    [
                        [0, 1, 2].map(|k| lo[k].min(cl[k])),
                        [0, 1, 2].map(|k| hi[k].max(ch[k])),
                    ]
                },
            )
        };
    }
    range
        .iter()
        .map(|[lo, hi]| Rgb([0, 1, 2].map(|k| 0.5 * (hi[k] - lo[k]).max(0.0))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A root with a leaf (B 1) and an internal child whose leaves have B 3 and 0: S is 1.5
    /// at the root, 1.5 at the internal child, 0 at every leaf.
    #[test]
    fn spreads_follow_the_leaves() {
        let kids = |id: usize| match id {
            0 => 1..3,
            2 => 3..5,
            _ => 0..0,
        };
        let b = [0.0, 1.0, 9.0, 3.0, 0.0];
        let s = leaf_spreads(5, kids, |id| Rgb([b[id] as f32; 3]));
        let got: Vec<f32> = s.iter().map(|c| c.0[0]).collect();
        assert_eq!(got, vec![1.5, 0.0, 1.5, 0.0, 0.0]);
    }
}
