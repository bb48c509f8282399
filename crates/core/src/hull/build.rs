//! Builds the hull of a program: samples S on a padded grid, offsets it by δ, extracts {S = δ}.

use super::HullMesh;
use super::budget::{MAX_BUILD_WORK, MAX_HULL_TRIANGLES, count, point_cost};
use super::grid::Grid;
use super::tetra;
use crate::ir::Program;
use glam::{UVec3, Vec3};

/// Largest [`HullSettings::resolution`] accepted: a hull is a coarse proxy, and beyond this the
/// grid would take hundreds of megabytes.
pub const MAX_HULL_RESOLUTION: u32 = 256;

/// How finely to sample the field for the hull.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullSettings {
    /// Grid cells along the longest axis of the shape's bounds. The offset δ is proportional to
    /// the cell size, so a finer grid gives a tighter (and heavier) hull.
    pub resolution: u32,
    /// Relative safety margin of the offset: δ = L · h · √3 · (1 + margin). It absorbs the
    /// rounding of `f32` grid positions and field values; 0 keeps only the bare bound.
    pub margin: f32,
}

impl Default for HullSettings {
    fn default() -> Self {
        Self {
            resolution: 32,
            margin: 0.05,
        }
    }
}

/// Why a hull could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HullError {
    /// The shape is unbounded, so no finite grid covers it.
    #[error(
        "the shape has infinite bounds ({min} to {max}), so no hull can enclose it; \
         a Plane brush, or a subtraction or intersection that leaves a half-space, makes the \
         shape unbounded: intersect it with a finite brush"
    )]
    Unbounded {
        /// Smallest corner of the program's bounds.
        min: Vec3,
        /// Largest corner of the program's bounds.
        max: Vec3,
    },
    /// The bounds hold no volume, so there is no surface to enclose.
    #[error("the shape's bounds ({min} to {max}) are empty or have zero size: nothing to enclose")]
    EmptyBounds {
        /// Smallest corner of the program's bounds.
        min: Vec3,
        /// Largest corner of the program's bounds.
        max: Vec3,
    },
    /// The resolution is zero or above [`MAX_HULL_RESOLUTION`].
    #[error("hull resolution must be between 1 and {MAX_HULL_RESOLUTION} cells, found {0}")]
    Resolution(u32),
    /// The margin is negative or not a number.
    #[error("hull margin must be a finite number of at least 0, found {0}")]
    Margin(f32),
    /// The program's Lipschitz bound cannot size the offset.
    #[error("the field's Lipschitz bound must be finite and positive, found {0}")]
    Lipschitz(f32),
    /// The requested isosurface offset is not a finite number.
    #[error("isosurface offset must be a finite number, found {0}")]
    Offset(f32),
    /// The caller cancelled the build (a newer edit made it stale).
    #[error("the hull build was cancelled")]
    Cancelled,
    /// The field evaluated to NaN, so inside and outside cannot be told apart there.
    #[error("the field is not a number at {0}")]
    NotANumber(Vec3),
    /// The offset is so large against the cell size that the grid would exceed
    /// [`MAX_GRID_VERTICES`] vertices.
    #[error(
        "an isosurface at offset {offset} with cells of {cell} needs a grid of {cells} cells, more than {MAX_GRID_VERTICES} vertices"
    )]
    GridTooLarge {
        /// The requested offset.
        offset: f32,
        /// The cell size.
        cell: f32,
        /// Cells per axis the grid would need.
        cells: UVec3,
    },
    /// Sampling the grid would take more than [`MAX_BUILD_WORK`] point evaluations ×
    /// instructions (checked before the grid is allocated).
    #[error(
        "hull: {} grid points × {cost} instructions a point is {} evaluations, more than the \
         build budget of {} (about 10 s); {LOWER_RESOLUTION}, now {resolution}, or use fewer \
         brushes",
        count(*.points), count(.points.saturating_mul(*.cost)), count(MAX_BUILD_WORK)
    )]
    WorkTooLarge {
        /// Grid points the build would sample.
        points: u64,
        /// Cost of one point ([`super::point_cost`]).
        cost: u64,
        /// The grid resolution asked for.
        resolution: u32,
    },
    /// The extracted surface passed [`MAX_HULL_TRIANGLES`] (extraction stopped there).
    #[error(
        "hull: the surface at resolution {resolution} has more than {} triangles, the hull and \
         mesh budget; {LOWER_RESOLUTION}, now {resolution}, or the repeat counts",
        count(MAX_HULL_TRIANGLES as u64)
    )]
    TooManyTriangles {
        /// The grid resolution asked for.
        resolution: u32,
    },
    /// Subdividing the hull for the view would pass [`super::MAX_SUBDIVIDED_TRIANGLES`] (the
    /// round that would is not made).
    #[error(
        "hull: subdividing for the view would make {} triangles, more than the budget of {}; \
         lower --subdiv-levels (now {levels}), raise --subdiv-px, or lower the hull resolution",
        count(*.triangles), count(super::MAX_SUBDIVIDED_TRIANGLES as u64)
    )]
    SubdivisionTooLarge {
        /// Triangles the next round of splitting would make.
        triangles: u64,
        /// The subdivision levels asked for.
        levels: u32,
    },
}

/// What to lower when a hull or mesh is over its budget, for the budget errors.
const LOWER_RESOLUTION: &str = "lower the grid resolution (render.hull_resolution or --hull-res; \
     --mesh-res for --method mesh; --resolution for export-mesh)";

/// Asked during a hull build whether to give up: true once the build is no longer wanted.
pub type Cancelled<'a> = &'a (dyn Fn() -> bool + Sync);

/// Most grid vertices an extraction samples (about 128 MiB of f32 values).
pub const MAX_GRID_VERTICES: u64 = 1 << 25;

/// Builds the hull of `program`: a closed, outward-wound mesh of {S = δ} that encloses {S ≤ 0}.
///
/// The grid has cubic cells of edge h = (longest side of `program.bounds`) / resolution and
/// covers the bounds grown by δ + h, with δ = L · h · √3 · (1 + margin) and L =
/// `program.lipschitz`. Vertices of the outer grid layer count as outside whatever the field says,
/// so the surface is closed even where the field underestimates distance far from the shape. The
/// enclosure argument is in `docs/hull.md`. A shape with no inside gives an empty mesh.
pub fn build_hull(program: &Program, settings: &HullSettings) -> Result<HullMesh, HullError> {
    build_hull_cancellable(program, settings, &|| false)
}

/// [`build_hull`], giving up with [`HullError::Cancelled`] soon after `cancelled` says so (it
/// is asked before each slab of the grid is sampled).
pub fn build_hull_cancellable(
    program: &Program,
    settings: &HullSettings,
    cancelled: Cancelled<'_>,
) -> Result<HullMesh, HullError> {
    let bounds = program.bounds;
    if !bounds.is_finite() {
        return Err(HullError::Unbounded {
            min: bounds.min,
            max: bounds.max,
        });
    }
    let longest = bounds.size().max_element();
    if bounds.is_empty() || longest <= 0.0 {
        return Err(HullError::EmptyBounds {
            min: bounds.min,
            max: bounds.max,
        });
    }
    if settings.resolution == 0 || settings.resolution > MAX_HULL_RESOLUTION {
        return Err(HullError::Resolution(settings.resolution));
    }
    if !(settings.margin.is_finite() && settings.margin >= 0.0) {
        return Err(HullError::Margin(settings.margin));
    }
    let lipschitz = program.lipschitz;
    if !(lipschitz.is_finite() && lipschitz > 0.0) {
        return Err(HullError::Lipschitz(lipschitz));
    }

    let cell = longest / settings.resolution as f32;
    let offset = lipschitz * cell * 3f32.sqrt() * (1.0 + settings.margin);
    extract_level_set(program, settings.resolution, cell, offset, cancelled)
}

/// Extracts the level set {S = `offset`} of `program` by marching tetrahedra on a cubic grid of
/// `resolution` cells along the longest side of `program.bounds`: an outward-wound closed mesh,
/// with `deformed` equal to `undeformed`.
///
/// [`build_hull`] is this at its offset δ. At offset 0 it is the plain polygonisation of the
/// surface (the piecewise-linear interpolant's zero set): vertices lie on grid edges where the
/// interpolated field crosses the level, so they sit within about a cell of the true surface, and
/// nothing encloses anything. The grid covers the bounds grown by `max(offset, 0)` plus one cell,
/// and its outer layer counts as outside, so the mesh is closed. A negative offset is allowed
/// (an inset surface).
pub fn extract_isosurface(
    program: &Program,
    resolution: u32,
    offset: f32,
) -> Result<HullMesh, HullError> {
    extract_isosurface_cancellable(program, resolution, offset, &|| false)
}

/// [`extract_isosurface`], giving up with [`HullError::Cancelled`] soon after `cancelled` says
/// so.
pub fn extract_isosurface_cancellable(
    program: &Program,
    resolution: u32,
    offset: f32,
    cancelled: Cancelled<'_>,
) -> Result<HullMesh, HullError> {
    let bounds = program.bounds;
    if !bounds.is_finite() {
        return Err(HullError::Unbounded {
            min: bounds.min,
            max: bounds.max,
        });
    }
    let longest = bounds.size().max_element();
    if bounds.is_empty() || longest <= 0.0 {
        return Err(HullError::EmptyBounds {
            min: bounds.min,
            max: bounds.max,
        });
    }
    if resolution == 0 || resolution > MAX_HULL_RESOLUTION {
        return Err(HullError::Resolution(resolution));
    }
    if !offset.is_finite() {
        return Err(HullError::Offset(offset));
    }
    extract_level_set(
        program,
        resolution,
        longest / resolution as f32,
        offset,
        cancelled,
    )
}

/// The shared body of [`build_hull`] and [`extract_isosurface`], with validated inputs;
/// `resolution` (cells along the longest side) only names the setting in budget errors.
fn extract_level_set(
    program: &Program,
    resolution: u32,
    cell: f32,
    offset: f32,
    cancelled: Cancelled<'_>,
) -> Result<HullMesh, HullError> {
    let bounds = program.bounds;
    let padded = bounds.expand(offset.max(0.0) + cell);
    // Cells per axis, rounded up so the grid reaches past the padded bounds on the far side too.
    let cells_f = (padded.size() / cell).ceil();
    let vertices = (cells_f + 1.0).as_dvec3();
    if !cells_f.is_finite() || vertices.x * vertices.y * vertices.z > MAX_GRID_VERTICES as f64 {
        return Err(HullError::GridTooLarge {
            offset,
            cell,
            cells: cells_f.min(glam::Vec3::splat(u32::MAX as f32)).as_uvec3(),
        });
    }
    let points = (vertices.x * vertices.y * vertices.z) as u64;
    let cost = point_cost(program);
    if points.saturating_mul(cost) > MAX_BUILD_WORK {
        return Err(HullError::WorkTooLarge {
            points,
            cost,
            resolution,
        });
    }
    let cells = cells_f.as_uvec3().max(UVec3::ONE);
    let mut grid = Grid::sample(program, padded.min, cell, cells + 1, cancelled);
    if cancelled() {
        return Err(HullError::Cancelled);
    }

    // f = S − δ, pushed away from zero so no surface vertex lands on a grid vertex (the sign,
    // which is all the enclosure argument uses, is unchanged), and forced outside on the border.
    let nudge = if offset > 0.0 {
        offset * 1e-4
    } else {
        cell * 1e-5
    };
    for k in 0..grid.dims.z {
        for j in 0..grid.dims.y {
            for i in 0..grid.dims.x {
                let v = UVec3::new(i, j, k);
                let index = grid.index(v);
                let s = grid.values[index];
                if s.is_nan() {
                    return Err(HullError::NotANumber(grid.point(v)));
                }
                let f = s - offset;
                grid.values[index] = if grid.is_border(v) || f >= 0.0 {
                    f.max(nudge)
                } else {
                    f.min(-nudge)
                };
            }
        }
    }

    let (undeformed, triangles) = tetra::extract(&grid, MAX_HULL_TRIANGLES)
        .ok_or(HullError::TooManyTriangles { resolution })?;
    drop(grid);
    Ok(HullMesh {
        deformed: undeformed.clone(),
        undeformed,
        triangles,
        offset,
        cell_size: cell,
    })
}
