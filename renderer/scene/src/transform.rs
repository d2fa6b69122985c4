//! Transforms: an object's model matrix from its translation, rotation and scale (or matrix),
//! and the camera's view and projection matrices.

use crate::*;
use glam::{Mat4, Quat, Vec3};

/// The object-to-world matrix, or the problem with the transform.
pub fn object_matrix(t: &Transform) -> Result<Mat4, (String, String)> {
    let m = if let Some(rows) = t.matrix {
        if t.translation.is_some() || t.rotation_quat.is_some() || t.rotation_euler_deg.is_some() || t.scale.is_some() {
            return Err(("/matrix".into(), "give either matrix or translation/rotation/scale, not both".into()));
        }
        Mat4::from_cols_array_2d(&rows).transpose()
    } else {
        if t.rotation_quat.is_some() && t.rotation_euler_deg.is_some() {
            return Err(("/rotation_quat".into(), "give either rotation_quat or rotation_euler_deg, not both".into()));
        }
        let rotation = if let Some(q) = t.rotation_quat {
            let q = Quat::from_array(q);
            if q.length() < 1e-9 {
                return Err(("/rotation_quat".into(), "the quaternion is zero".into()));
            }
            q.normalize()
        } else if let Some([x, y, z]) = t.rotation_euler_deg {
            Quat::from_rotation_z(z.to_radians()) * Quat::from_rotation_y(y.to_radians()) * Quat::from_rotation_x(x.to_radians())
        } else {
            Quat::IDENTITY
        };
        let scale = match t.scale {
            None => Vec3::ONE,
            Some(Scale::Uniform(s)) => Vec3::splat(s),
            Some(Scale::PerAxis(s)) => Vec3::from(s),
        };
        Mat4::from_scale_rotation_translation(scale, rotation, Vec3::from(t.translation.unwrap_or([0.0; 3])))
    };
    let det = m.determinant();
    if !det.is_finite() || det.abs() < 1e-12 {
        return Err((
            if t.matrix.is_some() { "/matrix" } else { "/scale" }.into(),
            "the transform is singular (it flattens the object)".into(),
        ));
    }
    Ok(m)
}

/// The camera's view and projection matrices: right-handed view space looking down -z,
/// WebGPU clip space with depth 0 at `near` and 1 at `far`.
pub fn camera_matrices(c: &Camera, aspect: f32) -> (Mat4, Mat4) {
    let (eye, target, up) = (Vec3::from(c.eye), Vec3::from(c.target), Vec3::from(c.up));
    let back = (eye - target).normalize();
    let right = up.cross(back).normalize();
    let true_up = back.cross(right);
    let view = Mat4::from_cols(
        glam::Vec4::new(right.x, true_up.x, back.x, 0.0),
        glam::Vec4::new(right.y, true_up.y, back.y, 0.0),
        glam::Vec4::new(right.z, true_up.z, back.z, 0.0),
        glam::Vec4::new(-right.dot(eye), -true_up.dot(eye), -back.dot(eye), 1.0),
    );
    let (n, f) = (c.near, c.far);
    let proj = match c.projection {
        Projection::Perspective => {
            let sy = 1.0 / (c.fov_y_deg.to_radians() / 2.0).tan();
            // z_ndc = (f (−z) − f n) / ((f − n)(−z)): 0 at z = −n, 1 at z = −f.
            Mat4::from_cols(
                glam::Vec4::new(sy / aspect, 0.0, 0.0, 0.0),
                glam::Vec4::new(0.0, sy, 0.0, 0.0),
                glam::Vec4::new(0.0, 0.0, f / (n - f), -1.0),
                glam::Vec4::new(0.0, 0.0, n * f / (n - f), 0.0),
            )
        }
        Projection::Orthographic => {
            let (h, w) = (c.ortho_height / 2.0, c.ortho_height * aspect / 2.0);
            Mat4::from_cols(
                glam::Vec4::new(1.0 / w, 0.0, 0.0, 0.0),
                glam::Vec4::new(0.0, 1.0 / h, 0.0, 0.0),
                glam::Vec4::new(0.0, 0.0, 1.0 / (n - f), 0.0),
                glam::Vec4::new(0.0, 0.0, n / (n - f), 1.0),
            )
        }
    };
    (view, proj)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(projection: Projection) -> Camera {
        Camera {
            projection,
            eye: [1.0, 2.0, 3.0],
            target: [1.0, 2.0, -1.0],
            up: [0.0, 1.0, 0.0],
            fov_y_deg: 90.0,
            ortho_height: 2.0,
            near: 0.5,
            far: 10.0,
        }
    }

    #[test]
    fn near_and_far_map_to_webgpu_depth_0_and_1() {
        for p in [Projection::Perspective, Projection::Orthographic] {
            let (view, proj) = camera_matrices(&cam(p), 1.0);
            let clip = |z: f32| {
                let c = proj * view * glam::Vec4::new(1.0, 2.0, 3.0 - z, 1.0);
                c.z / c.w
            };
            assert!(clip(0.5).abs() < 1e-6, "{p:?} near");
            assert!((clip(10.0) - 1.0).abs() < 1e-6, "{p:?} far");
        }
    }

    #[test]
    fn the_view_frame_is_right_handed_with_up_on_top() {
        let (view, proj) = camera_matrices(&cam(Projection::Perspective), 2.0);
        // A point 1 up and 1 right at distance 1 lands on the top-right of a 90° view.
        let c = proj * view * glam::Vec4::new(1.0 + 2.0, 2.0 + 1.0, 2.0, 1.0);
        assert!(((c.x / c.w) - 1.0).abs() < 1e-6 && ((c.y / c.w) - 1.0).abs() < 1e-6, "{c}");
    }

    #[test]
    fn euler_rotation_applies_x_then_y_then_z() {
        let t = Transform { rotation_euler_deg: Some([90.0, 90.0, 0.0]), ..Default::default() };
        let m = object_matrix(&t).unwrap();
        // +y rotated 90° about x gives +z, then 90° about y gives +x.
        let v = m.transform_vector3(Vec3::Y);
        assert!((v - Vec3::X).length() < 1e-6, "{v}");
    }

    #[test]
    fn matrix_rows_put_translation_in_the_last_column() {
        let t = Transform {
            matrix: Some([[1.0, 0.0, 0.0, 5.0], [0.0, 1.0, 0.0, 6.0], [0.0, 0.0, 1.0, 7.0], [0.0, 0.0, 0.0, 1.0]]),
            ..Default::default()
        };
        let m = object_matrix(&t).unwrap();
        assert_eq!(m.transform_point3(Vec3::ZERO), Vec3::new(5.0, 6.0, 7.0));
    }

    #[test]
    fn zero_scale_is_singular() {
        let t = Transform { scale: Some(Scale::PerAxis([1.0, 0.0, 1.0])), ..Default::default() };
        assert_eq!(object_matrix(&t).unwrap_err().0, "/scale");
    }
}
