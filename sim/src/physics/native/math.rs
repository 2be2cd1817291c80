//! Small fixed-size algebra in MuJoCo's conventions: 3-vectors, row-major 3×3 rotation matrices,
//! w-x-y-z quaternions, and spatial 6-vectors `[angular; linear]` (motions and forces).
//!
//! Everything is `f64` and allocation-free. `MIN_VAL` is MuJoCo's `mjMINVAL`: below it a length
//! counts as zero, and normalising falls back to a fixed unit vector instead of dividing by it.

/// MuJoCo's `mjMINVAL`.
pub(crate) const MIN_VAL: f64 = 1e-15;

pub(crate) type V3 = [f64; 3];
/// Row-major 3×3 matrix.
pub(crate) type M3 = [f64; 9];
/// Quaternion `w, x, y, z`.
pub(crate) type Quat = [f64; 4];
/// Spatial vector `[angular (3), linear (3)]`.
pub(crate) type V6 = [f64; 6];

pub(crate) const IDENTITY: M3 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

#[inline]
pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub(crate) fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `a + s·b`.
#[inline]
pub(crate) fn add_scaled(a: V3, b: V3, s: f64) -> V3 {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

#[inline]
pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline]
pub(crate) fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// `a / |a|` and `|a|`; `(1, 0, 0)` when `|a| < MIN_VAL` (MuJoCo's `mju_normalize3`).
#[inline]
pub(crate) fn normalize(a: V3) -> (V3, f64) {
    let n = norm(a);
    if n < MIN_VAL {
        ([1.0, 0.0, 0.0], n)
    } else {
        (scale(a, 1.0 / n), n)
    }
}

/// `R·v`.
#[inline]
pub(crate) fn mat_vec(r: &M3, v: V3) -> V3 {
    [r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2], r[6] * v[0] + r[7] * v[1] + r[8] * v[2]]
}

/// `Rᵀ·v`.
#[inline]
pub(crate) fn mat_t_vec(r: &M3, v: V3) -> V3 {
    [r[0] * v[0] + r[3] * v[1] + r[6] * v[2], r[1] * v[0] + r[4] * v[1] + r[7] * v[2], r[2] * v[0] + r[5] * v[1] + r[8] * v[2]]
}

/// Column `k` of `R` (the rotated `k`-th axis).
#[inline]
pub(crate) fn column(r: &M3, k: usize) -> V3 {
    [r[k], r[3 + k], r[6 + k]]
}

/// `A·B` (the tests' reference for the quaternion product).
#[cfg(test)]
fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut out = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
        }
    }
    out
}

/// `q1 ⊗ q2`.
#[inline]
pub(crate) fn quat_mul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// `q / |q|`; the identity when `|q| < MIN_VAL` (MuJoCo's `mju_normalize4`).
#[inline]
pub(crate) fn quat_normalize(q: Quat) -> Quat {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n < MIN_VAL {
        [1.0, 0.0, 0.0, 0.0]
    } else {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    }
}

/// The rotation by `angle` about the unit `axis`.
#[inline]
pub(crate) fn quat_axis_angle(axis: V3, angle: f64) -> Quat {
    let (s, c) = (0.5 * angle).sin_cos();
    [c, axis[0] * s, axis[1] * s, axis[2] * s]
}

/// `q v q*` for a unit quaternion: `v` turned by `q` (cheaper than building the matrix).
#[inline]
pub(crate) fn quat_rotate(q: Quat, v: V3) -> V3 {
    let u = [q[1], q[2], q[3]];
    let t = scale(cross(u, v), 2.0);
    add(add(v, scale(t, q[0])), cross(u, t))
}

/// The rotation matrix of a unit quaternion; applied as it is to products of unit quaternions,
/// unit only to round-off, as MuJoCo's `mju_quat2Mat` is.
pub(crate) fn quat_to_mat(q: Quat) -> M3 {
    let [w, x, y, z] = q;
    let (ww, xx, yy, zz) = (w * w, x * x, y * y, z * z);
    [
        ww + xx - yy - zz,
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        ww - xx + yy - zz,
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        ww - xx - yy + zz,
    ]
}

/// `normalise(q ⊗ exp(h·ω))` for a body-frame angular velocity `ω`: the quaternion after turning
/// at `ω` for `h` seconds (`q` need not be normalised; the product is normalised afterwards, which
/// differs from normalising `q` first by round-off only).
pub(crate) fn quat_integrate(q: Quat, omega: V3, h: f64) -> Quat {
    let (axis, speed) = normalize(omega);
    let turned = quat_mul(q, quat_axis_angle(axis, speed * h));
    quat_normalize(turned)
}

/// The motion cross product `v ×ₘ u` of spatial motions (`[ω×u_ω; ω×u_v + v_v×u_ω]`): how a
/// motion vector `u` fixed in a frame moving with `v` changes.
#[inline]
pub(crate) fn cross_motion(v: &V6, u: &V6) -> V6 {
    let (w, lin) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
    let (uw, ul) = ([u[0], u[1], u[2]], [u[3], u[4], u[5]]);
    let a = cross(w, uw);
    let b = add(cross(w, ul), cross(lin, uw));
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

/// The force cross product `v ×* f` (`[ω×f_τ + v_v×f_F; ω×f_F]`).
#[inline]
pub(crate) fn cross_force(v: &V6, f: &V6) -> V6 {
    let (w, lin) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
    let (ft, ff) = ([f[0], f[1], f[2]], [f[3], f[4], f[5]]);
    let a = add(cross(w, ft), cross(lin, ff));
    let b = cross(w, ff);
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

#[inline]
pub(crate) fn dot6(a: &V6, b: &V6) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]
}

/// `a += s·b` for spatial vectors.
#[inline]
pub(crate) fn add_scaled6(a: &mut V6, b: &V6, s: f64) {
    for k in 0..6 {
        a[k] += s * b[k];
    }
}

/// Spatial inertia `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz, h (3), m]` about a point `c` (`h = m·(com − c)`)
/// times a motion `[ω; v]` (the velocity of the point at `c`): the momentum `[I ω + h × v; m v − h × ω]`.
#[inline]
pub(crate) fn inertia_mul(i: &[f64; 10], v: &V6) -> V6 {
    let (w, lin) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
    let h = [i[6], i[7], i[8]];
    let m = i[9];
    let iw = [i[0] * w[0] + i[3] * w[1] + i[4] * w[2], i[3] * w[0] + i[1] * w[1] + i[5] * w[2], i[4] * w[0] + i[5] * w[1] + i[2] * w[2]];
    let a = add(iw, cross(h, lin));
    let b = sub(scale(lin, m), cross(h, w));
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_matrix_and_product_agree() {
        let a = quat_normalize([0.3, -0.2, 0.9, 0.1]);
        let b = quat_normalize([-0.5, 0.4, 0.1, 0.7]);
        let m = mat_mul(&quat_to_mat(a), &quat_to_mat(b));
        let p = quat_to_mat(quat_mul(a, b));
        for k in 0..9 {
            assert!((m[k] - p[k]).abs() < 1e-15, "entry {k}: {} vs {}", m[k], p[k]);
        }
        let v = [0.3, -1.2, 0.5];
        let back = mat_t_vec(&quat_to_mat(a), mat_vec(&quat_to_mat(a), v));
        assert!(norm(sub(back, v)) < 1e-15);
        assert!(norm(sub(quat_rotate(a, v), mat_vec(&quat_to_mat(a), v))) < 1e-15);
    }

    #[test]
    fn integrating_a_constant_rate_is_a_rotation_about_it() {
        let q = quat_integrate([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 2.0], 0.25);
        let half = 0.25f64; // angle 0.5, half angle 0.25
        assert!((q[0] - half.cos()).abs() < 1e-15 && (q[3] - half.sin()).abs() < 1e-15);
        assert_eq!(quat_integrate([2.0, 0.0, 0.0, 0.0], [0.0; 3], 0.1), [1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn spatial_inertia_is_symmetric_positive() {
        // A point mass m at r from c: kinetic energy ½ vᵀ (I v) equals ½ m |v_c + ω × r|².
        let (m, r) = (2.0, [0.1, -0.3, 0.2]);
        let d = dot(r, r);
        let i = [
            m * (d - r[0] * r[0]),
            m * (d - r[1] * r[1]),
            m * (d - r[2] * r[2]),
            -m * r[0] * r[1],
            -m * r[0] * r[2],
            -m * r[1] * r[2],
            m * r[0],
            m * r[1],
            m * r[2],
            m,
        ];
        let v = [0.4, 0.1, -0.7, 1.0, -2.0, 0.5];
        let energy = 0.5 * dot6(&v, &inertia_mul(&i, &v));
        let point = add([v[3], v[4], v[5]], cross([v[0], v[1], v[2]], r));
        assert!((energy - 0.5 * m * dot(point, point)).abs() < 1e-14);
    }
}
