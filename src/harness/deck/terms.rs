//! What a code fixes that the native solver runs either way: the tangential spring's
//! rotation with the contact plane (YADE rotates it, LIGGGHTS projects it). A deck of
//! the other way is refused by name; the comparator pairs the code with a Rust run of
//! the scene in the code's terms instead ([`in_terms_of`]).

use super::{check_expressible, unsupported, Code, DeckError};
use crate::compile::scene::Scene;
use crate::solver::contact::ShearRotation;

/// Refuse a tangential rotation `code` does not have, naming the one it has.
pub(super) fn check(code: Code, scene: &Scene) -> Result<(), DeckError> {
    if let Some(own) = own_shear_rotation(code).filter(|own| *own != scene.contact.shear_rotation) {
        let (given, how) = match own {
            ShearRotation::Rotate => (
                "project",
                "YADE's ScGeom always rotates the tangential spring with the contact plane",
            ),
            ShearRotation::Project => (
                "rotate",
                "LIGGGHTS's tangential_history always projects the spring onto the new contact plane, without \
                 restoring its magnitude and without the twist about the normal",
            ),
        };
        return Err(unsupported(
            code,
            format!(
                "contact.shear_rotation = \"{given}\": {how}; set \"{}\" (hydem runs both; `hydem compare` \
                 pairs {} with a Rust run of the scene so changed)",
                shear_rotation_name(own),
                code.name()
            ),
        ));
    }
    Ok(())
}

/// The one way `code` moves its tangential spring with the contact plane (`None`: the
/// native solver, which has both).
fn own_shear_rotation(code: Code) -> Option<ShearRotation> {
    match code {
        Code::Rust => None,
        Code::Yade => Some(ShearRotation::Rotate),
        Code::Liggghts => Some(ShearRotation::Project),
    }
}

/// The scene's spelling of a shear rotation.
fn shear_rotation_name(r: ShearRotation) -> &'static str {
    match r {
        ShearRotation::Rotate => "rotate",
        ShearRotation::Project => "project",
    }
}

/// A scene as `code` expresses it, where it differs from `scene` only in a setting the
/// native solver runs either way and `code` one way only (the tangential spring's
/// rotation): that scene, named `NAME@VALUE` (`dense-1mpa-small-xc@project`), and the
/// setting changed. `None` when the code expresses the scene as it is, or when it
/// refuses something else as well. The comparator pairs the code with a Rust run of
/// this scene instead of refusing it; the deck writers themselves refuse.
pub fn in_terms_of(code: Code, scene: &Scene) -> Option<(Scene, String)> {
    let own = own_shear_rotation(code).filter(|own| *own != scene.contact.shear_rotation)?;
    let mut s = scene.clone();
    s.contact.shear_rotation = own;
    check_expressible(code, &s).ok()?;
    let value = shear_rotation_name(own);
    s.name = Some(format!("{}@{value}", scene.name.as_deref().unwrap_or("scene")));
    Some((s, format!("contact.shear_rotation = \"{value}\"")))
}
