//! The filmstrip's page layout in pixels: what both the figure data (for a
//! legend key of readable length) and the SVG writer need to agree on.

use crate::math::Real;

/// The SVG's width, pixels.
pub(super) const WIDTH: Real = 1080.0;
/// Its margin, pixels.
pub(super) const MARGIN: Real = 20.0;
/// Largest width of a filmstrip panel, pixels.
pub(super) const FILM_PANEL: Real = 340.0;
/// Space between panels, pixels.
pub(super) const GAP: Real = 12.0;

/// Pixels per world unit in the filmstrip's panels, for a world view
/// `width` × `height` (world units).
pub(super) fn filmstrip_scale(width: Real, height: Real) -> Real {
    panel_width(width / height, WIDTH - 2.0 * MARGIN) / width
}

/// A filmstrip panel's width: as many columns as keep panels about 160
/// pixels high, at most [`FILM_PANEL`] wide.
/// `aspect` is the world view's width over its height; `inner` the pixels
/// available across.
pub(super) fn panel_width(aspect: Real, inner: Real) -> Real {
    let width = |c: Real| (inner - (c - 1.0) * GAP) / c;
    let columns = (1..=6)
        .map(|c| c as Real)
        .filter(|&c| width(c) <= FILM_PANEL)
        .min_by(|&a, &b| {
            let off = |c: Real| (width(c) / aspect - 160.0).abs();
            off(a).total_cmp(&off(b))
        })
        .unwrap_or(6.0);
    width(columns)
}
