//! One value per model: an array indexed by [`Model`], so a look-up can
//! neither miss nor mistype a key.

use std::ops::{Index, IndexMut};

use serde::ser::{Serialize, SerializeMap, Serializer};

use super::Model;

/// `T` for each of the four models, stored in the paper's order
/// ([`Model::ALL`]).
///
/// Serialised as a JSON object keyed by [`Model::name`] in the names'
/// alphabetical order (`affine`, `similarity`, `traditional`,
/// `variable_similarity`) — byte for byte what the string-keyed maps it
/// replaced wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PerModel<T>(pub [T; 4]);

impl<T> PerModel<T> {
    /// `f(model)` for each model.
    pub fn from_fn(mut f: impl FnMut(Model) -> T) -> Self {
        Self(Model::ALL.map(&mut f))
    }

    /// Each value through `f`.
    pub fn map<U>(self, f: impl FnMut(T) -> U) -> PerModel<U> {
        PerModel(self.0.map(f))
    }

    /// `(model, value)` in the paper's order.
    pub fn iter(&self) -> impl Iterator<Item = (Model, &T)> {
        Model::ALL.into_iter().zip(&self.0)
    }

    /// `(model, value)` by the model's name, the JSON's order.
    pub fn iter_by_name(&self) -> impl Iterator<Item = (Model, &T)> {
        let mut by_name = Model::ALL;
        by_name.sort_by_key(|m| m.name());
        by_name.into_iter().map(move |model| (model, &self[model]))
    }

    /// The values in the paper's order.
    pub fn values(&self) -> impl Iterator<Item = &T> {
        self.0.iter()
    }
}

impl<T, E> PerModel<Result<T, E>> {
    /// All four values, or the first error in the paper's order.
    pub fn transpose(self) -> Result<PerModel<T>, E> {
        let [a, b, c, d] = self.0;
        Ok(PerModel([a?, b?, c?, d?]))
    }
}

impl<T> Index<Model> for PerModel<T> {
    type Output = T;
    fn index(&self, model: Model) -> &T {
        &self.0[model.index()]
    }
}

impl<T> IndexMut<Model> for PerModel<T> {
    fn index_mut(&mut self, model: Model) -> &mut T {
        &mut self.0[model.index()]
    }
}

impl<T: Serialize> Serialize for PerModel<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(4))?;
        for (model, value) in self.iter_by_name() {
            map.serialize_entry(model.name(), value)?;
        }
        map.end()
    }
}
