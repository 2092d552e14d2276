//! Conversions to and from plain arrays (and, behind features, the math
//! types of nalgebra, glam and mint).

use super::{Mat3, Quat, Real, Vec3};

impl From<[Real; 3]> for Vec3 {
    fn from(a: [Real; 3]) -> Vec3 {
        Vec3(a)
    }
}

impl From<Vec3> for [Real; 3] {
    fn from(v: Vec3) -> [Real; 3] {
        v.0
    }
}

/// Rows of the matrix.
impl From<[[Real; 3]; 3]> for Mat3 {
    fn from(rows: [[Real; 3]; 3]) -> Mat3 {
        Mat3(rows)
    }
}

/// Rows of the matrix.
impl From<Mat3> for [[Real; 3]; 3] {
    fn from(m: Mat3) -> [[Real; 3]; 3] {
        m.0
    }
}

/// `[x, y, z, w]`, as stored (not normalised: see [`Quat::normalized`]).
impl From<[Real; 4]> for Quat {
    fn from(a: [Real; 4]) -> Quat {
        Quat(a)
    }
}

/// `[x, y, z, w]`.
impl From<Quat> for [Real; 4] {
    fn from(q: Quat) -> [Real; 4] {
        q.0
    }
}

/// [mint](https://docs.rs/mint): the interchange types other math crates convert through.
#[cfg(feature = "mint")]
mod with_mint {
    use super::{Mat3, Quat, Vec3};

    impl From<mint::Vector3<f64>> for Vec3 {
        fn from(v: mint::Vector3<f64>) -> Vec3 {
            Vec3([v.x, v.y, v.z])
        }
    }

    impl From<Vec3> for mint::Vector3<f64> {
        fn from(v: Vec3) -> mint::Vector3<f64> {
            mint::Vector3 {
                x: v.0[0],
                y: v.0[1],
                z: v.0[2],
            }
        }
    }

    impl From<mint::Point3<f64>> for Vec3 {
        fn from(p: mint::Point3<f64>) -> Vec3 {
            Vec3([p.x, p.y, p.z])
        }
    }

    impl From<Vec3> for mint::Point3<f64> {
        fn from(v: Vec3) -> mint::Point3<f64> {
            mint::Point3 {
                x: v.0[0],
                y: v.0[1],
                z: v.0[2],
            }
        }
    }

    /// Row-major, as `Mat3`.
    impl From<mint::RowMatrix3<f64>> for Mat3 {
        fn from(m: mint::RowMatrix3<f64>) -> Mat3 {
            let r = |v: mint::Vector3<f64>| [v.x, v.y, v.z];
            Mat3([r(m.x), r(m.y), r(m.z)])
        }
    }

    impl From<Mat3> for mint::RowMatrix3<f64> {
        fn from(m: Mat3) -> mint::RowMatrix3<f64> {
            let r = |k: usize| mint::Vector3::from(m.0[k]);
            mint::RowMatrix3 {
                x: r(0),
                y: r(1),
                z: r(2),
            }
        }
    }

    /// Column-major, as glam and nalgebra store theirs.
    impl From<mint::ColumnMatrix3<f64>> for Mat3 {
        fn from(m: mint::ColumnMatrix3<f64>) -> Mat3 {
            Mat3::from_cols(m.x.into(), m.y.into(), m.z.into())
        }
    }

    impl From<Mat3> for mint::ColumnMatrix3<f64> {
        fn from(m: Mat3) -> mint::ColumnMatrix3<f64> {
            mint::ColumnMatrix3 {
                x: m.col(0).into(),
                y: m.col(1).into(),
                z: m.col(2).into(),
            }
        }
    }

    /// mint's quaternion is `s + v` (scalar apart); kinetree's `[x, y, z, w]`.
    impl From<mint::Quaternion<f64>> for Quat {
        fn from(q: mint::Quaternion<f64>) -> Quat {
            Quat([q.v.x, q.v.y, q.v.z, q.s])
        }
    }

    impl From<Quat> for mint::Quaternion<f64> {
        fn from(q: Quat) -> mint::Quaternion<f64> {
            let [x, y, z, w] = q.0;
            mint::Quaternion {
                v: mint::Vector3 { x, y, z },
                s: w,
            }
        }
    }
}

/// [glam](https://docs.rs/glam)'s double-precision types (`DVec3`, `DMat3`, `DQuat`, `DAffine3`).
#[cfg(feature = "glam")]
mod with_glam {
    use super::{Mat3, Quat, Vec3};
    use crate::spatial::Pose;

    impl From<glam::DVec3> for Vec3 {
        fn from(v: glam::DVec3) -> Vec3 {
            Vec3(v.to_array())
        }
    }

    impl From<Vec3> for glam::DVec3 {
        fn from(v: Vec3) -> glam::DVec3 {
            glam::DVec3::from_array(v.0)
        }
    }

    /// glam is column-major: the same matrix, its storage transposed.
    impl From<glam::DMat3> for Mat3 {
        fn from(m: glam::DMat3) -> Mat3 {
            Mat3::from_cols(m.x_axis.into(), m.y_axis.into(), m.z_axis.into())
        }
    }

    impl From<Mat3> for glam::DMat3 {
        fn from(m: Mat3) -> glam::DMat3 {
            glam::DMat3::from_cols(m.col(0).into(), m.col(1).into(), m.col(2).into())
        }
    }

    /// Both store `[x, y, z, w]`.
    impl From<glam::DQuat> for Quat {
        fn from(q: glam::DQuat) -> Quat {
            Quat(q.to_array())
        }
    }

    impl From<Quat> for glam::DQuat {
        fn from(q: Quat) -> glam::DQuat {
            glam::DQuat::from_array(q.0)
        }
    }

    /// `a_from_b` as the affine map `p_a = R p_b + t`.
    impl From<Pose> for glam::DAffine3 {
        fn from(p: Pose) -> glam::DAffine3 {
            glam::DAffine3::from_mat3_translation(p.rotation.into(), p.translation.into())
        }
    }

    /// The rotation and translation of an affine map (its linear part taken
    /// as is: a map with scale gives a pose that is not rigid).
    impl From<glam::DAffine3> for Pose {
        fn from(a: glam::DAffine3) -> Pose {
            Pose::new(a.matrix3.into(), a.translation.into())
        }
    }
}

/// [nalgebra](https://docs.rs/nalgebra)'s `Vector3`, `Matrix3`, `UnitQuaternion` and `Isometry3`.
#[cfg(feature = "nalgebra")]
mod with_nalgebra {
    use super::{Mat3, Quat, Vec3};
    use crate::spatial::Pose;

    impl From<nalgebra::Vector3<f64>> for Vec3 {
        fn from(v: nalgebra::Vector3<f64>) -> Vec3 {
            Vec3([v.x, v.y, v.z])
        }
    }

    impl From<Vec3> for nalgebra::Vector3<f64> {
        fn from(v: Vec3) -> nalgebra::Vector3<f64> {
            nalgebra::Vector3::new(v.0[0], v.0[1], v.0[2])
        }
    }

    impl From<nalgebra::Matrix3<f64>> for Mat3 {
        fn from(m: nalgebra::Matrix3<f64>) -> Mat3 {
            Mat3(std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])))
        }
    }

    impl From<Mat3> for nalgebra::Matrix3<f64> {
        fn from(m: Mat3) -> nalgebra::Matrix3<f64> {
            nalgebra::Matrix3::from_fn(|r, c| m.0[r][c])
        }
    }

    /// nalgebra builds quaternions as `(w, i, j, k)`; kinetree stores `[x, y, z, w]`.
    impl From<nalgebra::UnitQuaternion<f64>> for Quat {
        fn from(q: nalgebra::UnitQuaternion<f64>) -> Quat {
            Quat([q.i, q.j, q.k, q.w])
        }
    }

    /// Renormalised, as nalgebra's unit quaternions must be.
    impl From<Quat> for nalgebra::UnitQuaternion<f64> {
        fn from(q: Quat) -> nalgebra::UnitQuaternion<f64> {
            let [x, y, z, w] = q.0;
            nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
        }
    }

    impl From<Pose> for nalgebra::Isometry3<f64> {
        fn from(p: Pose) -> nalgebra::Isometry3<f64> {
            let r = nalgebra::Rotation3::from_matrix_unchecked(p.rotation.into());
            nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::from(nalgebra::Vector3::from(p.translation)),
                nalgebra::UnitQuaternion::from_rotation_matrix(&r),
            )
        }
    }

    impl From<nalgebra::Isometry3<f64>> for Pose {
        fn from(i: nalgebra::Isometry3<f64>) -> Pose {
            let r: nalgebra::Matrix3<f64> = i.rotation.to_rotation_matrix().into_inner();
            Pose::new(r.into(), i.translation.vector.into())
        }
    }
}

#[cfg(test)]
mod tests {
    #[allow(unused_imports)]
    use super::{Mat3, Quat, Vec3};

    /// A rotation, a vector and a quaternion to send through every library and back.
    #[allow(dead_code)]
    fn samples() -> (Vec3, Mat3, Quat) {
        let r = Mat3::from_rpy(0.3, -0.2, 1.1);
        (Vec3::new(0.5, -1.5, 2.25), r, Quat::from_rotation(&r))
    }

    #[cfg(feature = "mint")]
    #[test]
    fn mint_round_trips_and_keeps_the_layouts() {
        let (v, m, q) = samples();
        assert_eq!(Vec3::from(mint::Vector3::from(v)), v);
        assert_eq!(Vec3::from(mint::Point3::from(v)), v);
        assert_eq!(Mat3::from(mint::RowMatrix3::from(m)), m);
        assert_eq!(Mat3::from(mint::ColumnMatrix3::from(m)), m);
        let rows: mint::RowMatrix3<f64> = m.into();
        assert_eq!(rows.x.y, m.0[0][1]);
        let cols: mint::ColumnMatrix3<f64> = m.into();
        assert_eq!(cols.x.y, m.0[1][0]);
        let mq: mint::Quaternion<f64> = q.into();
        assert_eq!((mq.s, mq.v.x), (q.0[3], q.0[0]));
        assert_eq!(Quat::from(mq), q);
    }

    #[cfg(feature = "glam")]
    #[test]
    fn glam_round_trips_and_rotates_as_kinetree_does() {
        let (v, m, q) = samples();
        let gm: glam::DMat3 = m.into();
        let gv: glam::DVec3 = v.into();
        assert!((Vec3::from(gm * gv) - m.mul_vec(v)).norm() < 1e-15);
        let gq: glam::DQuat = q.into();
        assert!((Vec3::from(gq * gv) - q.to_rotation().mul_vec(v)).norm() < 1e-14);
        assert_eq!(Mat3::from(gm), m);
        assert_eq!(Quat::from(gq), q);
        let pose = crate::spatial::Pose::new(m, v);
        let a: glam::DAffine3 = pose.into();
        let p = Vec3::new(0.1, 0.2, 0.3);
        assert!(
            (Vec3::from(a.transform_point3(p.into())) - pose.transform_point(p)).norm() < 1e-15
        );
        assert_eq!(crate::spatial::Pose::from(a), pose);
    }

    #[cfg(feature = "nalgebra")]
    #[test]
    fn nalgebra_round_trips_and_rotates_as_kinetree_does() {
        let (v, m, q) = samples();
        let nm: nalgebra::Matrix3<f64> = m.into();
        let nv: nalgebra::Vector3<f64> = v.into();
        assert!((Vec3::from(nm * nv) - m.mul_vec(v)).norm() < 1e-15);
        let nq: nalgebra::UnitQuaternion<f64> = q.into();
        assert!((Vec3::from(nq * nv) - q.to_rotation().mul_vec(v)).norm() < 1e-14);
        assert_eq!(Mat3::from(nm), m);
        assert!(Quat::from(nq)
            .0
            .iter()
            .zip(q.0)
            .all(|(a, b)| (a - b).abs() < 1e-15));
        let pose = crate::spatial::Pose::new(m, v);
        let iso: nalgebra::Isometry3<f64> = pose.into();
        let p = Vec3::new(0.1, 0.2, 0.3);
        let moved = iso.transform_point(&nalgebra::Point3::new(p.x(), p.y(), p.z()));
        assert!((Vec3::new(moved.x, moved.y, moved.z) - pose.transform_point(p)).norm() < 1e-14);
        let back = crate::spatial::Pose::from(iso);
        assert!(back.rotation.max_abs_diff(&m) < 1e-14 && back.translation == v);
    }
}
