//! Checks on a glTF accessor before the glTF library reads it.
//!
//! The library's reader (gltf 1.4.1) trusts what its validation leaves unchecked. On the inputs
//! below it panics or allocates without bound, so each is refused here first, with the place and
//! the reason (the `scene` fuzz target found the first two):
//! - an index or texture-coordinate accessor of a component type the reader does not expect
//!   (`unreachable!` in `Reader::read_indices` and `read_tex_coords`);
//! - a buffer view whose `byteStride` is shorter than one element (an `assert!` in `Item::from_slice`);
//! - a count of 0, or a sparse count of 0 (an underflow in the end offset);
//! - a count of billions without a buffer view (a sparse accessor's zeros are made one by one
//!   before anything can be checked);
//! - a count whose elements run past the end of the buffer view (the reader stops there without a
//!   word: a mesh lost its last triangles, or its indices were no longer a multiple of 3).
use gltf::accessor::{Accessor, DataType, Dimensions};
use gltf::buffer::View;

/// What an attribute or index accessor must be: its component types, its shape, and the most
/// elements it may have.
pub(crate) struct Wanted<'a> {
    pub types: &'a [DataType],
    pub dims: Dimensions,
    pub most: usize,
}

/// `Ok` when the library's reader can read `acc` without panicking and within `most` elements;
/// else the reason, for the caller to place.
pub(crate) fn check(acc: &Accessor, want: &Wanted) -> Result<(), String> {
    let ty = acc.data_type();
    if !want.types.contains(&ty) {
        return Err(format!(
            "component type {ty:?}, where {} is needed",
            names(want.types)
        ));
    }
    if acc.dimensions() != want.dims {
        return Err(format!(
            "type {:?}, where {:?} is needed",
            acc.dimensions(),
            want.dims
        ));
    }
    let count = acc.count();
    if count == 0 {
        return Err("a count of 0 (glTF wants at least 1)".into());
    }
    if count > want.most {
        return Err(format!(
            "a count of {count}, more than the {} it may have",
            want.most
        ));
    }
    let size = acc.size();
    if let Some(view) = acc.view() {
        within(&view, acc.offset(), size, count, "its")?;
    }
    if let Some(sparse) = acc.sparse() {
        let n = sparse.count();
        if n == 0 || n > count {
            return Err(format!(
                "a sparse count of {n}, where 1 to the accessor's count {count} is allowed"
            ));
        }
        let indices = sparse.indices();
        // The library's validation accepts only U8, U16 and U32 here.
        let index_size = indices.index_type().size();
        within(
            &indices.view(),
            indices.offset(),
            index_size,
            n,
            "its sparse indices'",
        )?;
        let values = sparse.values();
        within(&values.view(), values.offset(), size, n, "its sparse values'")?;
    }
    Ok(())
}

/// The stride of `view` holds an element of `size` bytes, and `count` elements from `offset` lie
/// inside it: `offset + stride (count - 1) + size <= byteLength` (glTF 2.0, 3.6.2.4).
fn within(view: &View, offset: usize, size: usize, count: usize, whose: &str) -> Result<(), String> {
    let stride = view.stride().unwrap_or(size);
    if stride < size {
        return Err(format!(
            "{whose} buffer view's byteStride {stride} is shorter than one element ({size} bytes)"
        ));
    }
    let end = stride
        .checked_mul(count.saturating_sub(1))
        .and_then(|s| s.checked_add(offset))
        .and_then(|s| s.checked_add(size));
    if end.is_none_or(|end| end > view.length()) {
        return Err(format!(
            "{whose} {count} elements from byteOffset {offset} lie outside its buffer view ({} bytes)",
            view.length()
        ));
    }
    Ok(())
}

fn names(types: &[DataType]) -> String {
    types
        .iter()
        .map(|t| format!("{t:?}"))
        .collect::<Vec<_>>()
        .join(" or ")
}
