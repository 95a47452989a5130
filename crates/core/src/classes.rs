//! Path classes of a glass primitive: their keys, human-readable labels, stable small ids, and the
//! listing that says which classes were pruned and why.
//!
//! A class is the sequence of surface events an eye ray goes through: which surface of the
//! primitive it meets, and whether it refracts through it or reflects on it. The same key names
//! the same class in f64 and f32 and on the GPU.

use alloc::string::String;
use alloc::vec::Vec;

use crate::{FresnelModel, Interaction, MAX_EVENTS};

/// The class id of eye rays that meet no glass primitive.
pub const NO_GLASS: u16 = 0;
/// The class id of eye rays whose class is not in a primitive's set (more events than enumerated,
/// or a class the solvers do not handle); they are counted, never drawn.
pub const OTHER: u16 = u16::MAX;

/// A path class: at most [`MAX_EVENTS`] surface events, in the order the eye ray meets them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ClassKey {
    len: u8,
    hits: [u8; MAX_EVENTS],
}

impl Default for ClassKey {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl ClassKey {
    /// No event: the eye ray meets no glass.
    pub const EMPTY: ClassKey = ClassKey {
        len: 0,
        hits: [0; MAX_EVENTS],
    };

    /// The key with one more event; `None` past [`MAX_EVENTS`] or for a surface index over 127.
    pub fn with(mut self, surface: u8, interaction: Interaction) -> Option<Self> {
        if self.len as usize >= MAX_EVENTS || surface > 127 {
            return None;
        }
        let bit = u8::from(interaction == Interaction::Reflect);
        self.hits[self.len as usize] = (surface << 1) | bit;
        self.len += 1;
        Some(self)
    }

    /// A key from a list of events (`None` when too long).
    pub fn from_events(events: &[(u8, Interaction)]) -> Option<Self> {
        events.iter().try_fold(Self::EMPTY, |k, &(s, i)| k.with(s, i))
    }

    /// The number of events.
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// `true` for the key of rays that meet no glass.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Event `i`: its surface and interaction.
    pub fn get(&self, i: usize) -> Option<(u8, Interaction)> {
        if i >= self.len() {
            return None;
        }
        let h = self.hits[i];
        let interaction = if h & 1 == 1 {
            Interaction::Reflect
        } else {
            Interaction::Refract
        };
        Some((h >> 1, interaction))
    }

    /// The events in order.
    pub fn events(&self) -> impl Iterator<Item = (u8, Interaction)> + '_ {
        (0..self.len()).filter_map(|i| self.get(i))
    }

    /// The key without its last event.
    pub fn parent(&self) -> Self {
        let mut k = *self;
        if k.len > 0 {
            k.len -= 1;
            k.hits[k.len as usize] = 0;
        }
        k
    }

    /// `true` when an eye ray starting outside the glass ends inside it (an odd number of refractions).
    pub fn ends_in_glass(&self) -> bool {
        self.events().filter(|e| e.1 == Interaction::Refract).count() % 2 == 1
    }

    /// The label of the class: surfaces joined by `>`; a refraction is the surface's name, a
    /// reflection from outside `reflect(name)`, one inside the glass `tir(name)` where `total(i)`
    /// says every ray of the class is totally reflected at event `i`, else `r(name)`. A class that
    /// ends in the glass ends with `>glass`.
    pub fn label(&self, name: impl Fn(u8) -> &'static str, total: impl Fn(usize) -> bool) -> String {
        let mut s = String::new();
        let mut in_glass = false;
        for (i, (surface, interaction)) in self.events().enumerate() {
            if i > 0 {
                s.push('>');
            }
            let n = name(surface);
            match (interaction, in_glass) {
                (Interaction::Refract, _) => {
                    s.push_str(n);
                    in_glass = !in_glass;
                }
                (Interaction::Reflect, false) => {
                    s.push_str("reflect(");
                    s.push_str(n);
                    s.push(')');
                }
                (Interaction::Reflect, true) => {
                    s.push_str(if total(i) { "tir(" } else { "r(" });
                    s.push_str(n);
                    s.push(')');
                }
            }
        }
        if self.is_empty() {
            s.push_str("direct");
        } else if in_glass {
            s.push_str(">glass");
        }
        s
    }
}

/// Why a class was left out for this eye.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, thiserror::Error)]
pub enum Pruned {
    /// The eye is behind the surface the class starts on: it cannot see that face.
    #[error("the eye cannot see the face the class starts on")]
    HiddenFace,
    /// The largest Fresnel weight any ray of the class can have is below the threshold.
    #[error("its largest possible Fresnel weight is below the threshold")]
    BelowWeight,
    /// Every ray of the class is totally reflected where the class needs it to refract (for
    /// example a cuboid's adjacent-face exit for n > sqrt(2)).
    #[error("impossible for this index: total internal reflection where it must refract")]
    ImpossibleForIor,
    /// The class ends inside the primitive, and no object was declared inside it.
    #[error("it ends inside the primitive, where there is no object")]
    NothingInside,
    /// The solvers do not handle this class for this eye (the classifier still reports it).
    #[error("not solved for this eye position")]
    Unsupported,
}

/// What to enumerate and what to prune.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassOptions {
    /// The largest number of events of a class (default 4: every figure of the chapter; Fig. 15(d)
    /// is refract in, two total reflections, refract out).
    pub max_events: usize,
    /// Classes whose largest possible weight is below this are pruned (default 1/512, under one
    /// 8-bit level).
    pub min_weight: f64,
    /// Keep the classes that end inside the primitive (objects inside the glass or the cup).
    pub inside: bool,
    /// The Fresnel model of the weight bound ([`FresnelModel::Off`] prunes nothing by weight).
    pub fresnel: FresnelModel,
}

impl Default for ClassOptions {
    fn default() -> Self {
        Self {
            max_events: 4,
            min_weight: 1.0 / 512.0,
            inside: false,
            fresnel: FresnelModel::Exact,
        }
    }
}

impl ClassOptions {
    /// The reasons shared by every primitive, after its own: a class that ends inside when no
    /// object is (`NothingInside`), a bound under the threshold (`BelowWeight`).
    pub fn prune(&self, ends_inside: bool, max_weight: f64) -> Option<Pruned> {
        if ends_inside && !self.inside {
            Some(Pruned::NothingInside)
        } else if max_weight < self.min_weight {
            Some(Pruned::BelowWeight)
        } else {
            None
        }
    }
}

/// One class of a primitive, as listed for an eye.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassInfo {
    /// The stable id: the class's position in the primitive's full enumeration for its number of
    /// events (independent of the eye and the index), from 1 ([`NO_GLASS`] is 0).
    pub id: u16,
    /// The event sequence.
    pub key: ClassKey,
    /// The human-readable label.
    pub label: String,
    /// An upper bound of the Fresnel weight of any ray of the class from this eye.
    pub max_weight: f64,
    /// `None` when kept, else why it was pruned.
    pub pruned: Option<Pruned>,
}

/// The classes of a primitive for one eye: all of them, with the pruned ones marked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClassSet {
    classes: Vec<ClassInfo>,
    index: Vec<(ClassKey, u16)>,
}

impl ClassSet {
    /// A set from a listing whose ids are distinct.
    pub fn new(mut classes: Vec<ClassInfo>) -> Self {
        classes.sort_by_key(|c| c.id);
        let mut index: Vec<_> = classes.iter().map(|c| (c.key, c.id)).collect();
        index.sort();
        Self { classes, index }
    }

    /// The set of a primitive's full enumeration, in its stable order (`(key, ends inside the
    /// primitive)`): each class's id is its position from 1, its label from `label`, its bound and
    /// pruning reason from `judge`.
    pub fn enumerated(
        classes: impl IntoIterator<Item = (ClassKey, bool)>,
        label: impl Fn(&ClassKey) -> String,
        mut judge: impl FnMut(&ClassKey, bool) -> (f64, Option<Pruned>),
    ) -> Self {
        let list = classes
            .into_iter()
            .enumerate()
            .map(|(i, (key, inside))| {
                let (max_weight, pruned) = judge(&key, inside);
                ClassInfo {
                    id: (i + 1) as u16,
                    key,
                    label: label(&key),
                    max_weight,
                    pruned,
                }
            })
            .collect();
        Self::new(list)
    }

    /// The id of a key, [`NO_GLASS`] for the empty key, [`OTHER`] when not in the set.
    pub fn id_of(&self, key: &ClassKey) -> u16 {
        if key.is_empty() {
            return NO_GLASS;
        }
        match self.index.binary_search_by(|(k, _)| k.cmp(key)) {
            Ok(i) => self.index[i].1,
            Err(_) => OTHER,
        }
    }

    /// The class of an id.
    pub fn get(&self, id: u16) -> Option<&ClassInfo> {
        self.classes
            .binary_search_by_key(&id, |c| c.id)
            .ok()
            .map(|i| &self.classes[i])
    }

    /// The class of a key.
    pub fn find(&self, key: &ClassKey) -> Option<&ClassInfo> {
        self.get(self.id_of(key))
    }

    /// Every class, pruned or not, by id.
    pub fn all(&self) -> &[ClassInfo] {
        &self.classes
    }

    /// The classes kept for this eye.
    pub fn kept(&self) -> impl Iterator<Item = &ClassInfo> {
        self.classes.iter().filter(|c| c.pruned.is_none())
    }

    /// The class with this label.
    pub fn by_label(&self, label: &str) -> Option<&ClassInfo> {
        self.classes.iter().find(|c| c.label == label)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip_and_label() {
        let k = ClassKey::from_events(&[
            (2, Interaction::Refract),
            (0, Interaction::Reflect),
            (3, Interaction::Refract),
        ])
        .unwrap();
        assert_eq!(k.len(), 3);
        assert_eq!(k.get(1), Some((0, Interaction::Reflect)));
        assert!(!k.ends_in_glass());
        assert!(k.parent().ends_in_glass());
        let names = ["x+", "x-", "top", "bottom"];
        assert_eq!(k.label(|s| names[s as usize], |_| true), "top>tir(x+)>bottom");
        assert_eq!(k.label(|s| names[s as usize], |_| false), "top>r(x+)>bottom");
        assert_eq!(
            k.parent().label(|s| names[s as usize], |_| true),
            "top>tir(x+)>glass"
        );
        let r = ClassKey::from_events(&[(2, Interaction::Reflect)]).unwrap();
        assert_eq!(r.label(|s| names[s as usize], |_| true), "reflect(top)");
    }

    #[test]
    fn ids_by_key() {
        let a = ClassKey::from_events(&[(1, Interaction::Reflect)]).unwrap();
        let b = ClassKey::from_events(&[(1, Interaction::Refract), (0, Interaction::Refract)]).unwrap();
        let set = ClassSet::new(alloc::vec![
            ClassInfo {
                id: 2,
                key: b,
                label: "b".into(),
                max_weight: 1.0,
                pruned: None
            },
            ClassInfo {
                id: 1,
                key: a,
                label: "a".into(),
                max_weight: 1.0,
                pruned: None
            },
        ]);
        assert_eq!(set.id_of(&a), 1);
        assert_eq!(set.id_of(&b), 2);
        assert_eq!(set.id_of(&ClassKey::EMPTY), NO_GLASS);
        assert_eq!(set.id_of(&b.parent()), OTHER);
        assert_eq!(set.get(2).unwrap().label, "b");
    }
}
