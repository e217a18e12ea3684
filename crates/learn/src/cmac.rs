//! CMAC neural network (Albus's Cerebellar Model Arithmetic Computer), section 7.1 of
//! Benbrahim & Franklin (1997), with the learning rules of eq. (1)/(14) (reinforcement)
//! and eq. (3) (LMS).
//!
//! # Model
//! A CMAC here is `layers` "boxes" networks in parallel (section 7.1): every layer
//! partitions the input space into boxes, each box holds one weight per output, and the
//! output is the **average** of the weights of the one box activated in each layer.
//!
//! **Resolution.** Following section 4.1 ("an input resolution of 10 means that the CMAC
//! can read 10 distinct values for that input"), each input's range is quantised into
//! `resolution` cells (of equal width, or with the explicit interior `edges` for the
//! paper's "different size regions"). A box spans `layers` consecutive cells on every
//! input, and layer `i` is shifted by `shift[i]` cells, by default `i` cells (that is,
//! box size / layers, as in Albus's CMAC and the paper's "each layer is shifted by S/N").
//! Custom per-layer, per-input shifts give the paper's "irregular shifting distances".
//! Two inputs that fall in the same cell always give the same output.
//!
//! **Box numbering (eq. 16).** On one input with `L` layers, box `j` of a layer shifted by
//! `s` cells covers cells `j*L + s - (L-1) ..= j*L + s` (clipped to the range), so the box
//! holding cell `q` is `j = (q + L - 1 - s) / L`. Box 0 of every layer therefore contains
//! cell 0, and no box number is negative. This is the numbering that eq. (16) implies:
//! for the three-layer example of Figure 27, `x1`, `x2` and `x3` lie in cells 5, 7 and 9
//! and activate boxes (layer 0, 1, 2) = (2, 2, 1), (3, 2, 2) and (3, 3, 3), exactly the
//! `a_{i,j}` of eq. (16); see `CmacConfig::figure27` and the tests.
//!
//! **Clipping.** A [`InputKind::Clipped`] input outside `[min, max]` reads as its end
//! cell, which is how the posture CMAC "truncates" its inputs at ±π/5 (section 4.1).
//!
//! **Periodic inputs.** A [`InputKind::Periodic`] input has period `max - min`; `min` and
//! `max` are the same point. Its cells lie on a circle and so do its boxes: the box index
//! is `((q + L - 1 - s) mod R) / L`, so boxes straddle the seam and training just before
//! the seam generalises to just after it (not merely `x mod period`). When `L` divides
//! `R` every box is `L` cells wide; otherwise each layer has one short box of `R mod L`
//! cells; with the default shifts (layer `i` by `i` cells) those short boxes sit side by
//! side, all in one part of the circle. A periodic input accepts shifts up to its
//! resolution, which also move where each layer's short box falls: shifts of about
//! `i R / L` spread them evenly round the circle (see [`balanced_periodic_shifts`]). The CPG
//! reads its time input as a periodic input (section 4.1: "the time t is periodic with
//! period T").
//!
//! **Learning rate normalisation.** The output is `a = (1/L) Σ w`, so literally
//! `∂a/∂w = 1/L`. We fold that `1/L` into α, in other words each active weight moves by
//! `α r̂ (y − a)` (eq. 1, 14) or `α (y − a)` (LMS, eq. 3), and the output at the trained
//! point moves by the same amount. One LMS step with `α = 1` therefore reaches the
//! target at that input, matching the paper's remarks that learning rates near 1 are
//! used and that SSR "is designed to work best with a learning rate equal to 1"
//! (section 5). The paper's literal eq. (1) with rate α′ equals ours with `α = α′/L`.
//!
//! **Memory.** A dense table holds one weight vector per possible box (`layers × Π boxes
//! per input`). When that is too big, a hashed table of a stated number of cells holds
//! them; distinct boxes may then share a cell, and the CMAC counts the cells that were
//! written by more than one distinct box (the collision count of
//! [`Cmac::memory_stats`]). [`Memory::Auto`] picks dense up to
//! [`AUTO_DENSE_MAX_WEIGHTS`] weights and otherwise a hashed table of that many weights.
//!
//! The hot path ([`Cmac::activate`], [`Cmac::output_at`], [`Cmac::reinforce`]) does not
//! allocate: an [`Activation`] is a fixed array of at most [`MAX_LAYERS`] cells.

use crate::error::{check_finite, check_finite_scalar, check_len, LearnError};
use serde::{Deserialize, Serialize};

/// Per-layer shifts for a periodic input of `resolution` cells and `layers` layers that
/// spread the layers' short boxes (when `layers` does not divide `resolution`) evenly round
/// the circle: layer `i` is shifted by `round(i resolution / layers)` cells. When the
/// resolution is even and the layer count is even, shifting the input by half a period
/// maps the layers onto one another, so a function and its half-period shift (a biped's
/// two legs) are represented alike.
pub fn balanced_periodic_shifts(resolution: usize, layers: usize) -> Vec<usize> {
    (0..layers)
        .map(|i| ((i * resolution) as f64 / layers as f64).round() as usize % resolution.max(1))
        .collect()
}

/// Most generalisation layers a CMAC may have (an [`Activation`] is a fixed array).
pub const MAX_LAYERS: usize = 32;

/// Largest table, in weights (cells × outputs), that [`Memory::Auto`] keeps dense; beyond
/// it, Auto uses a hashed table of this many weights (8 MiB of `f64`).
pub const AUTO_DENSE_MAX_WEIGHTS: usize = 1 << 20;

/// Largest table, in weights, that any memory may allocate (1 GiB of `f64`), so that an
/// absurd configuration is an error instead of an out-of-memory abort.
pub const MAX_TABLE_WEIGHTS: usize = 1 << 27;

/// How an input treats values outside its range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum InputKind {
    /// Values below `min` read as the first cell, values above `max` as the last one.
    Clipped,
    /// The input is periodic with period `max - min`; cells and boxes wrap around.
    Periodic,
}

/// One CMAC input: its range, resolution, clipping or periodicity, and optional
/// non-uniform cell edges.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputSpec {
    /// Human-readable name, used in error messages (e.g. `"posture_rad"`).
    pub name: String,
    /// Lower end of the range, in the input's own units.
    pub min: f64,
    /// Upper end of the range; for a periodic input `max - min` is the period.
    pub max: f64,
    /// Number of distinct values the CMAC reads on this input (cells), at least 1.
    pub resolution: usize,
    /// Clipped or periodic.
    pub kind: InputKind,
    /// Optional interior cell boundaries, `resolution - 1` strictly increasing values
    /// strictly inside `(min, max)`; cell `c` is `[edges[c-1], edges[c])`. `None` means
    /// equal cells.
    #[serde(default)]
    pub edges: Option<Vec<f64>>,
}

impl InputSpec {
    /// A clipped input with equal cells.
    pub fn clipped(name: &str, min: f64, max: f64, resolution: usize) -> Self {
        InputSpec {
            name: name.to_string(),
            min,
            max,
            resolution,
            kind: InputKind::Clipped,
            edges: None,
        }
    }

    /// A periodic input with equal cells; `max - min` is the period.
    pub fn periodic(name: &str, min: f64, max: f64, resolution: usize) -> Self {
        InputSpec {
            kind: InputKind::Periodic,
            ..InputSpec::clipped(name, min, max, resolution)
        }
    }

    /// The same input with explicit interior cell edges (see [`InputSpec::edges`]).
    pub fn with_edges(mut self, edges: Vec<f64>) -> Self {
        self.edges = Some(edges);
        self
    }
}

/// Where the weights live.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Memory {
    /// Dense if at most [`AUTO_DENSE_MAX_WEIGHTS`] weights, else hashed to that many.
    /// Resolved when the CMAC is built; [`Cmac::config`] reports the choice.
    Auto,
    /// One weight vector for every possible box.
    Dense,
    /// A hashed table of `cells` weight vectors (each of `outputs` weights).
    Hashed {
        /// Number of table cells.
        cells: usize,
    },
}

/// Everything that defines a CMAC's structure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CmacConfig {
    /// The inputs, in the order `x` is passed.
    pub inputs: Vec<InputSpec>,
    /// Length of the output vector (e.g. 6 joint angles for the CPG).
    pub outputs: usize,
    /// Number of generalisation layers, 1 to [`MAX_LAYERS`]; a box spans this many cells.
    pub layers: usize,
    /// Optional shifts in cells, `shifts[layer][input]`, each below `layers` (below the
    /// resolution for a periodic input, where a larger shift also moves the seam). `None`
    /// means layer `i` is shifted by `i` cells on every input.
    #[serde(default)]
    pub shifts: Option<Vec<Vec<usize>>>,
    /// Dense or hashed weight table.
    #[serde(default = "memory_auto")]
    pub memory: Memory,
}

fn memory_auto() -> Memory {
    Memory::Auto
}

impl CmacConfig {
    /// A configuration with default shifts and [`Memory::Auto`].
    pub fn new(inputs: Vec<InputSpec>, outputs: usize, layers: usize) -> Self {
        CmacConfig {
            inputs,
            outputs,
            layers,
            shifts: None,
            memory: Memory::Auto,
        }
    }

    /// The same configuration with custom shifts (`shifts[layer][input]`, in cells).
    pub fn with_shifts(mut self, shifts: Vec<Vec<usize>>) -> Self {
        self.shifts = Some(shifts);
        self
    }

    /// The same configuration with the given memory.
    pub fn with_memory(mut self, memory: Memory) -> Self {
        self.memory = memory;
        self
    }

    /// The three-layer, one-input CMAC of Figure 27: input `x` on `[0, 12]` read as 12
    /// cells of width 1, 3 layers, 1 output. `x1`, `x2`, `x3` of eq. (16) are the cell
    /// centres 5.5, 7.5 and 9.5 (cells 5, 7, 9), see the module docs.
    pub fn figure27() -> Self {
        CmacConfig::new(vec![InputSpec::clipped("x", 0.0, 12.0, 12)], 1, 3)
    }
}

/// The boxes one input activates: the table cell of each layer's box.
///
/// Obtained from [`Cmac::activate`] and used with [`Cmac::output_at`] and
/// [`Cmac::reinforce`], so that the action generated at time t can be reinforced after the
/// reinforcement arrives without recomputing the lookup.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Activation {
    layers: usize,
    cells: [u32; MAX_LAYERS],
    keys: [u64; MAX_LAYERS],
}

impl Activation {
    /// Number of layers (one active box each).
    pub fn layers(&self) -> usize {
        self.layers
    }

    /// Table cell of the active box in each layer; weight `k` of layer `i`'s box is
    /// `weights()[cells()[i] * outputs + k]`.
    pub fn cells(&self) -> &[u32] {
        &self.cells[..self.layers]
    }

    /// Whether the two activations share at least one box (same layer, same box). In a
    /// hashed table two different boxes can also share a cell (a collision), which this
    /// does not report.
    pub fn shares_box_with(&self, other: &Activation) -> bool {
        let n = self.layers.min(other.layers);
        (0..n).any(|i| self.keys[i] == other.keys[i])
    }
}

/// Per-input quantiser, derived from an [`InputSpec`].
#[derive(Clone, Debug)]
struct Quantiser {
    min: f64,
    period: f64,
    cells_per_unit: f64,
    resolution: usize,
    periodic: bool,
    edges: Option<Vec<f64>>,
}

impl Quantiser {
    /// Cell index in `0..resolution` of a finite input value.
    #[inline]
    fn cell(&self, x: f64) -> usize {
        let last = (self.resolution - 1) as f64;
        let x = if self.periodic {
            // rem_euclid may round up to exactly `period` for a value just below the seam;
            // that value truly lies in the last cell, which the clamp below gives it.
            self.min + (x - self.min).rem_euclid(self.period)
        } else {
            x
        };
        match &self.edges {
            // Interior edges only, so values outside the range land in the end cells.
            Some(edges) => edges.partition_point(|&e| e <= x),
            None => ((x - self.min) * self.cells_per_unit)
                .floor()
                .clamp(0.0, last) as usize,
        }
    }
}

/// Collision bookkeeping of a hashed table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct HashTracking {
    /// Key of the first box that wrote each cell, or `EMPTY`.
    owner: Vec<u64>,
    /// Whether a second distinct box has written the cell.
    shared: Vec<bool>,
    /// Number of `true` entries in `shared`.
    collisions: usize,
}

const EMPTY: u64 = u64::MAX;

/// What is serialised: the configuration and the learned state. Everything else is
/// derived again, and validated, on load.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct CmacState {
    config: CmacConfig,
    weights: Vec<f64>,
    #[serde(default)]
    hash_tracking: Option<HashTracking>,
}

/// A CMAC: see the module documentation.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "CmacState", into = "CmacState")]
pub struct Cmac {
    config: CmacConfig,
    quantisers: Vec<Quantiser>,
    /// `offsets[layer * inputs + input] = layers - 1 - shift`, so box = (cell + offset) / L.
    offsets: Vec<usize>,
    /// Stride of each input's box number in a layer's flattened box index.
    strides: Vec<u64>,
    /// Number of distinct boxes in one layer (product over inputs).
    boxes_per_layer: u64,
    /// Number of boxes on each input.
    boxes_per_input: Vec<usize>,
    /// `Some(cells)` for a hashed table.
    hashed_cells: Option<usize>,
    weights: Vec<f64>,
    tracking: Option<HashTracking>,
}

impl PartialEq for Cmac {
    fn eq(&self, other: &Self) -> bool {
        // The derived fields follow from the config, so config + learned state suffice.
        self.config == other.config
            && self.tracking == other.tracking
            && self.weights.len() == other.weights.len()
            && self
                .weights
                .iter()
                .zip(&other.weights)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

impl From<Cmac> for CmacState {
    fn from(c: Cmac) -> Self {
        CmacState {
            config: c.config,
            weights: c.weights,
            hash_tracking: c.tracking,
        }
    }
}

impl TryFrom<CmacState> for Cmac {
    type Error = LearnError;

    fn try_from(state: CmacState) -> Result<Self, LearnError> {
        let mut cmac = Cmac::new(state.config)?;
        cmac.set_weights(&state.weights)?;
        match (&cmac.tracking, state.hash_tracking) {
            (None, None) => {}
            (Some(_), Some(t)) => {
                let cells = cmac.table_cells();
                let consistent = t.owner.len() == cells
                    && t.shared.len() == cells
                    && t.shared.iter().filter(|&&s| s).count() == t.collisions;
                if !consistent {
                    return Err(LearnError::invalid(
                        "hash_tracking",
                        "does not match the hashed table size",
                    ));
                }
                cmac.tracking = Some(t);
            }
            (Some(_), None) => {
                return Err(LearnError::invalid(
                    "hash_tracking",
                    "missing for a hashed table",
                ))
            }
            (None, Some(_)) => {
                return Err(LearnError::invalid(
                    "hash_tracking",
                    "given for a dense table",
                ))
            }
        }
        Ok(cmac)
    }
}

/// splitmix64's finaliser: a fixed, platform-independent hash of a box key.
#[inline]
fn mix(key: u64) -> u64 {
    let mut z = key.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn validate_input(d: usize, spec: &InputSpec) -> Result<Quantiser, LearnError> {
    let p = |field: &str| format!("inputs[{d}].{field}");
    let name = &spec.name;
    if !spec.min.is_finite() {
        return Err(LearnError::invalid(
            p("min"),
            format!("input `{name}`: must be finite, got {}", spec.min),
        ));
    }
    if !spec.max.is_finite() {
        return Err(LearnError::invalid(
            p("max"),
            format!("input `{name}`: must be finite, got {}", spec.max),
        ));
    }
    if spec.min >= spec.max {
        return Err(LearnError::invalid(
            p("max"),
            format!(
                "input `{name}`: range is empty, max {} must exceed min {}",
                spec.max, spec.min
            ),
        ));
    }
    let span = spec.max - spec.min;
    if !span.is_finite() {
        return Err(LearnError::invalid(
            p("max"),
            format!("input `{name}`: max - min overflows"),
        ));
    }
    if spec.resolution == 0 {
        return Err(LearnError::invalid(
            p("resolution"),
            format!("input `{name}`: must be at least 1"),
        ));
    }
    if let Some(edges) = &spec.edges {
        if edges.len() != spec.resolution - 1 {
            return Err(LearnError::invalid(
                p("edges"),
                format!(
                    "input `{name}`: needs resolution - 1 = {} interior edges, got {}",
                    spec.resolution - 1,
                    edges.len()
                ),
            ));
        }
        let mut previous = spec.min;
        for (k, &e) in edges.iter().enumerate() {
            if !(e.is_finite() && e > previous && e < spec.max) {
                return Err(LearnError::invalid(
                    format!("inputs[{d}].edges[{k}]"),
                    format!("input `{name}`: edges must be finite, strictly increasing and strictly inside (min, max), got {e}"),
                ));
            }
            previous = e;
        }
    }
    Ok(Quantiser {
        min: spec.min,
        period: span,
        cells_per_unit: spec.resolution as f64 / span,
        resolution: spec.resolution,
        periodic: spec.kind == InputKind::Periodic,
        edges: spec.edges.clone(),
    })
}

/// The shifts in cells, `shifts[layer][input]`: the configured ones, checked (one row per
/// layer, one shift per input, each below its limit), or by default layer `i` by `i` cells.
fn resolve_shifts(
    configured: &Option<Vec<Vec<usize>>>,
    layers: usize,
    quantisers: &[Quantiser],
) -> Result<Vec<Vec<usize>>, LearnError> {
    let n_inputs = quantisers.len();
    Ok(match configured {
        None => (0..layers).map(|i| vec![i; n_inputs]).collect(),
        Some(s) => {
            if s.len() != layers {
                return Err(LearnError::invalid(
                    "shifts",
                    format!("needs one row per layer ({layers}), got {}", s.len()),
                ));
            }
            for (i, row) in s.iter().enumerate() {
                if row.len() != n_inputs {
                    return Err(LearnError::invalid(
                        format!("shifts[{i}]"),
                        format!("needs one shift per input ({n_inputs}), got {}", row.len()),
                    ));
                }
                // On a line a shift of L cells or more repeats a smaller one; on a circle
                // (a periodic input) it also moves the seam, so any shift below the
                // resolution is meaningful there.
                let limit = |d: usize| {
                    if quantisers[d].periodic {
                        quantisers[d].resolution
                    } else {
                        layers
                    }
                };
                if let Some(d) = (0..row.len()).find(|&d| row[d] >= limit(d)) {
                    let what = if quantisers[d].periodic {
                        "the resolution of this periodic input"
                    } else {
                        "the number of layers"
                    };
                    return Err(LearnError::invalid(
                        format!("shifts[{i}][{d}]"),
                        format!("must be below {what} ({}), got {}", limit(d), row[d]),
                    ));
                }
            }
            s.clone()
        }
    })
}

/// `offsets[layer * inputs + input]`, in cells, from the shifts: `layers - 1 - shift` on a
/// clipped input, the same taken round the circle on a periodic one.
fn layer_offsets(shifts: &[Vec<usize>], layers: usize, quantisers: &[Quantiser]) -> Vec<usize> {
    let n_inputs = quantisers.len();
    let mut offsets = vec![0usize; layers * n_inputs];
    for (i, row) in shifts.iter().enumerate() {
        for (d, &s) in row.iter().enumerate() {
            let q = &quantisers[d];
            offsets[i * n_inputs + d] = if q.periodic {
                (layers - 1 + q.resolution - s % q.resolution) % q.resolution
            } else {
                layers - 1 - s
            };
        }
    }
    offsets
}

/// Boxes per input: enough for the largest box index any layer can produce.
fn count_boxes_per_input(quantisers: &[Quantiser], offsets: &[usize], layers: usize) -> Vec<usize> {
    let n_inputs = quantisers.len();
    quantisers
        .iter()
        .enumerate()
        .map(|(d, q)| {
            if q.periodic {
                q.resolution.div_ceil(layers)
            } else {
                let max_offset = (0..layers)
                    .map(|i| offsets[i * n_inputs + d])
                    .max()
                    .unwrap_or(0);
                (q.resolution - 1 + max_offset) / layers + 1
            }
        })
        .collect()
}

/// Each input's stride in a layer's flattened box index, and the number of boxes in one
/// layer; errors if `layers` times that would not stay below `u64::MAX`.
fn box_strides(boxes_per_input: &[usize], layers: usize) -> Result<(Vec<u64>, u128), LearnError> {
    // Flattened box index of layer i: i * boxes_per_layer + Σ box_d * stride_d. It must
    // fit below u64::MAX (which marks an empty hashed cell).
    let mut strides = vec![0u64; boxes_per_input.len()];
    let mut boxes_per_layer: u128 = 1;
    for (d, &n) in boxes_per_input.iter().enumerate() {
        strides[d] = boxes_per_layer as u64;
        boxes_per_layer *= n as u128;
        if boxes_per_layer * layers as u128 >= u64::MAX as u128 {
            return Err(LearnError::invalid(
                "inputs",
                "too many boxes: layers × Π boxes per input must stay below 2^64",
            ));
        }
    }
    Ok((strides, boxes_per_layer))
}

/// [`Memory::Auto`] resolved for a table of `dense_cells` boxes of `outputs` weights: dense
/// up to [`AUTO_DENSE_MAX_WEIGHTS`] weights, else hashed to that many. Other memories are
/// returned unchanged.
fn resolve_auto_memory(memory: Memory, dense_cells: u128, outputs: usize) -> Memory {
    if memory != Memory::Auto {
        return memory;
    }
    if dense_cells * outputs as u128 <= AUTO_DENSE_MAX_WEIGHTS as u128 {
        Memory::Dense
    } else {
        Memory::Hashed {
            cells: (AUTO_DENSE_MAX_WEIGHTS / outputs).max(1),
        }
    }
}

/// The table's number of cells, and `Some(cells)` for a hashed table; errors if it would
/// exceed [`MAX_TABLE_WEIGHTS`]. `memory` must already be resolved (not Auto).
fn table_size(
    memory: Memory,
    dense_cells: u128,
    outputs: usize,
) -> Result<(usize, Option<usize>), LearnError> {
    let outputs = outputs as u128;
    Ok(match memory {
        Memory::Dense => {
            if dense_cells * outputs > MAX_TABLE_WEIGHTS as u128 {
                return Err(LearnError::invalid(
                    "memory",
                    format!(
                        "a dense table needs {} weights, more than the limit {MAX_TABLE_WEIGHTS}; use Memory::Hashed",
                        dense_cells * outputs
                    ),
                ));
            }
            (dense_cells as usize, None)
        }
        Memory::Hashed { cells } => {
            if cells == 0 || cells as u128 * outputs > MAX_TABLE_WEIGHTS as u128 {
                return Err(LearnError::invalid(
                    "memory.cells",
                    format!("must be between 1 and {MAX_TABLE_WEIGHTS} / outputs, got {cells}"),
                ));
            }
            (cells, Some(cells))
        }
        Memory::Auto => unreachable!("resolved above"),
    })
}

impl Cmac {
    /// Build a CMAC with all weights zero. Errors name the bad parameter.
    pub fn new(config: CmacConfig) -> Result<Self, LearnError> {
        let mut config = config;
        if config.inputs.is_empty() {
            return Err(LearnError::invalid("inputs", "need at least one input"));
        }
        if config.outputs == 0 {
            return Err(LearnError::invalid("outputs", "must be at least 1"));
        }
        if config.layers == 0 || config.layers > MAX_LAYERS {
            return Err(LearnError::invalid(
                "layers",
                format!("must be between 1 and {MAX_LAYERS}, got {}", config.layers),
            ));
        }
        let layers = config.layers;
        let quantisers = config
            .inputs
            .iter()
            .enumerate()
            .map(|(d, spec)| validate_input(d, spec))
            .collect::<Result<Vec<_>, _>>()?;

        let shifts = resolve_shifts(&config.shifts, layers, &quantisers)?;
        let offsets = layer_offsets(&shifts, layers, &quantisers);
        let boxes_per_input = count_boxes_per_input(&quantisers, &offsets, layers);
        let (strides, boxes_per_layer) = box_strides(&boxes_per_input, layers)?;
        let dense_cells = boxes_per_layer * layers as u128;

        config.memory = resolve_auto_memory(config.memory, dense_cells, config.outputs);
        let (cells, hashed_cells) = table_size(config.memory, dense_cells, config.outputs)?;
        let tracking = hashed_cells.map(|n| HashTracking {
            owner: vec![EMPTY; n],
            shared: vec![false; n],
            collisions: 0,
        });
        Ok(Cmac {
            weights: vec![0.0; cells * config.outputs],
            config,
            quantisers,
            offsets,
            strides,
            boxes_per_layer: boxes_per_layer as u64,
            boxes_per_input,
            hashed_cells,
            tracking,
        })
    }

    /// The configuration, with [`Memory::Auto`] resolved to the memory actually used.
    pub fn config(&self) -> &CmacConfig {
        &self.config
    }

    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.config.inputs.len()
    }

    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.config.outputs
    }

    /// Number of generalisation layers.
    pub fn layers(&self) -> usize {
        self.config.layers
    }

    /// Number of cells in the weight table (each holds `outputs` weights).
    pub fn table_cells(&self) -> usize {
        self.weights.len() / self.config.outputs
    }

    /// Number of weights (`table_cells × outputs`).
    pub fn num_weights(&self) -> usize {
        self.weights.len()
    }

    /// Number of boxes on each input in one layer.
    pub fn boxes_per_input(&self) -> &[usize] {
        &self.boxes_per_input
    }

    /// `(table cells, collisions)`: the table size and, for a hashed table, the number of
    /// cells written by more than one distinct box so far (always 0 when dense).
    pub fn memory_stats(&self) -> (usize, usize) {
        (
            self.table_cells(),
            self.tracking.as_ref().map_or(0, |t| t.collisions),
        )
    }

    /// All weights, cell-major: weight `k` of cell `c` is at `c * outputs + k`.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Replace all weights (same layout as [`Cmac::weights`]); all must be finite.
    pub fn set_weights(&mut self, weights: &[f64]) -> Result<(), LearnError> {
        check_len("weights", weights.len(), self.weights.len())?;
        check_finite("weights", weights)?;
        self.weights.copy_from_slice(weights);
        Ok(())
    }

    /// Set every weight to `value` (initialisation); the output is then `value` everywhere.
    pub fn fill_weights(&mut self, value: f64) -> Result<(), LearnError> {
        check_finite_scalar("value", value)?;
        self.weights.fill(value);
        Ok(())
    }

    fn check_input(&self, x: &[f64]) -> Result<(), LearnError> {
        check_len("x", x.len(), self.inputs())?;
        check_finite("x", x)
    }

    /// Box number of each input in layer `layer`, as `j` in `a_{i,j}` of eq. (16).
    /// For inspection and tests; allocates.
    pub fn boxes(&self, x: &[f64], layer: usize) -> Result<Vec<usize>, LearnError> {
        self.check_input(x)?;
        if layer >= self.layers() {
            return Err(LearnError::invalid(
                "layer",
                format!("must be below {}, got {layer}", self.layers()),
            ));
        }
        Ok(self
            .quantisers
            .iter()
            .enumerate()
            .map(|(d, q)| self.box_on_input(d, q, q.cell(x[d]), layer))
            .collect())
    }

    #[inline]
    fn box_on_input(&self, d: usize, q: &Quantiser, cell: usize, layer: usize) -> usize {
        let shifted = cell + self.offsets[layer * self.inputs() + d];
        let shifted = if q.periodic {
            shifted % q.resolution
        } else {
            shifted
        };
        shifted / self.layers()
    }

    #[inline]
    fn cell_of_key(&self, key: u64) -> u32 {
        match self.hashed_cells {
            None => key as u32,
            Some(n) => (mix(key) % n as u64) as u32,
        }
    }

    /// Table cell holding box `boxes` (one box number per input) of layer `layer`, so that
    /// single weights `a_{i,j}` can be read or set through [`Cmac::weights`].
    pub fn cell_of(&self, layer: usize, boxes: &[usize]) -> Result<usize, LearnError> {
        if layer >= self.layers() {
            return Err(LearnError::invalid(
                "layer",
                format!("must be below {}, got {layer}", self.layers()),
            ));
        }
        check_len("boxes", boxes.len(), self.inputs())?;
        let mut key = layer as u64 * self.boxes_per_layer;
        for (d, &b) in boxes.iter().enumerate() {
            if b >= self.boxes_per_input[d] {
                return Err(LearnError::invalid(
                    format!("boxes[{d}]"),
                    format!("input has {} boxes, got box {b}", self.boxes_per_input[d]),
                ));
            }
            key += b as u64 * self.strides[d];
        }
        Ok(self.cell_of_key(key) as usize)
    }

    /// Which box each layer activates for input `x`. Errors on a wrong length or a
    /// non-finite input.
    pub fn activate(&self, x: &[f64]) -> Result<Activation, LearnError> {
        self.check_input(x)?;
        let layers = self.layers();
        let mut act = Activation {
            layers,
            cells: [0; MAX_LAYERS],
            keys: [0; MAX_LAYERS],
        };
        for (i, key) in act.keys[..layers].iter_mut().enumerate() {
            *key = i as u64 * self.boxes_per_layer;
        }
        // Input-outer loop: each input is quantised once, then its box number is added to
        // every layer's key.
        for (d, q) in self.quantisers.iter().enumerate() {
            let cell = q.cell(x[d]);
            let stride = self.strides[d];
            for (i, key) in act.keys[..layers].iter_mut().enumerate() {
                *key += self.box_on_input(d, q, cell, i) as u64 * stride;
            }
        }
        for i in 0..layers {
            act.cells[i] = self.cell_of_key(act.keys[i]);
        }
        Ok(act)
    }

    fn check_activation(&self, act: &Activation) -> Result<(), LearnError> {
        let cells = self.table_cells();
        if act.layers != self.layers() || act.cells().iter().any(|&c| c as usize >= cells) {
            return Err(LearnError::invalid(
                "act",
                "activation does not belong to this CMAC",
            ));
        }
        Ok(())
    }

    /// Output `k` for an activation: the average of the active boxes' weights.
    #[inline]
    fn output_k(&self, act: &Activation, k: usize) -> f64 {
        let outputs = self.outputs();
        let sum: f64 = act
            .cells()
            .iter()
            .map(|&c| self.weights[c as usize * outputs + k])
            .sum();
        sum / self.layers() as f64
    }

    /// The CMAC output for `x`, written into `out` (length `outputs`).
    pub fn output(&self, x: &[f64], out: &mut [f64]) -> Result<(), LearnError> {
        let act = self.activate(x)?;
        self.output_at(&act, out)
    }

    /// The CMAC output for a previously computed activation.
    ///
    /// Returns an error (rather than panicking) if `out` has the wrong length or `act`
    /// came from a CMAC of another shape.
    pub fn output_at(&self, act: &Activation, out: &mut [f64]) -> Result<(), LearnError> {
        self.check_activation(act)?;
        check_len("out", out.len(), self.outputs())?;
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.output_k(act, k);
        }
        Ok(())
    }

    /// Scalar output of a one-output CMAC (convenience for critics).
    pub(crate) fn output_scalar(&self, act: &Activation) -> f64 {
        self.output_k(act, 0)
    }

    /// LMS step (eq. 3 with r̂ = 1): each active weight of output `k` moves by
    /// `alpha * (target[k] - a[k])`. With `alpha = 1` the output at `x` becomes `target`.
    pub fn lms(&mut self, x: &[f64], target: &[f64], alpha: f64) -> Result<(), LearnError> {
        let act = self.activate(x)?;
        self.update(&act, target, "target", 1.0, alpha)
    }

    /// Reinforcement step, eq. (1)/(14): each active weight of output `k` moves by
    /// `alpha * r_hat * (y[k] - a[k])`, with `a` the current output at `act` and `y` the
    /// action actually taken. `r_hat` is the factor from an [`crate::Exploration`] rule.
    pub fn reinforce(
        &mut self,
        act: &Activation,
        y: &[f64],
        r_hat: f64,
        alpha: f64,
    ) -> Result<(), LearnError> {
        self.update(act, y, "y", r_hat, alpha)
    }

    /// Move the output at `act` by `delta[k]` for each output `k` (every active weight
    /// moves by `delta[k]`). The primitive under LMS, eq. (1) and the TD update of eq. (6).
    pub fn add_to_output(&mut self, act: &Activation, delta: &[f64]) -> Result<(), LearnError> {
        self.check_activation(act)?;
        check_len("delta", delta.len(), self.outputs())?;
        check_finite("delta", delta)?;
        self.apply(act, |k, _| delta[k])
    }

    /// Move the active weights of every output by `alpha * gain * (y[k] - a[k])`.
    fn update(
        &mut self,
        act: &Activation,
        y: &[f64],
        y_name: &'static str,
        gain: f64,
        alpha: f64,
    ) -> Result<(), LearnError> {
        self.check_activation(act)?;
        check_len(y_name, y.len(), self.outputs())?;
        check_finite(y_name, y)?;
        check_finite_scalar("r_hat", gain)?;
        check_finite_scalar("alpha", alpha)?;
        if alpha < 0.0 {
            return Err(LearnError::invalid(
                "alpha",
                format!("must not be negative, got {alpha}"),
            ));
        }
        self.apply(act, |k, a| alpha * gain * (y[k] - a))
    }

    /// Add `delta_of(k, a_k)` to every active weight of output `k`, where `a_k` is the
    /// current output; validates everything before writing anything.
    fn apply(
        &mut self,
        act: &Activation,
        delta_of: impl Fn(usize, f64) -> f64,
    ) -> Result<(), LearnError> {
        let outputs = self.outputs();
        let layers = self.layers() as f64;
        // First pass: validate every change before writing any. A hashed table can map two
        // layers to one cell, which then moves by up to `layers` deltas; if `w + layers *
        // delta` is finite then so is every partial sum on the way.
        for k in 0..outputs {
            let delta = delta_of(k, self.output_k(act, k));
            for &c in act.cells() {
                let index = c as usize * outputs + k;
                if !(self.weights[index] + layers * delta).is_finite() {
                    return Err(LearnError::WeightOverflow { weight: index });
                }
            }
        }
        // Second pass: write. Output k's delta depends only on output k's weights, so
        // recomputing it here gives the value validated above.
        for k in 0..outputs {
            let delta = delta_of(k, self.output_k(act, k));
            for &c in act.cells() {
                self.weights[c as usize * outputs + k] += delta;
            }
        }
        if let Some(t) = &mut self.tracking {
            for (&c, &key) in act.cells().iter().zip(&act.keys[..act.layers]) {
                let c = c as usize;
                if t.owner[c] == EMPTY {
                    t.owner[c] = key;
                } else if t.owner[c] != key && !t.shared[c] {
                    t.shared[c] = true;
                    t.collisions += 1;
                }
            }
        }
        Ok(())
    }
}

/// CMAC shapes like the robot's, for this crate's own tests. The robot's CMACs are built by
/// `biped-control` from the scenario's sizes (`cpg.size`, `posture.size`, `height.size`):
/// that is the one place their shapes live, so this crate stays free of robot presets.
#[cfg(test)]
pub(crate) mod test_shapes {
    use super::{CmacConfig, InputSpec};
    use std::f64::consts::PI;

    /// The CPG actor CMAC of sections 3.1 and 4.1: inputs time, walking period and step
    /// length, resolution 10 each, 4 layers, 6 joint-angle outputs.
    ///
    /// Interpretation: the time input is periodic with the walking period `T`, which is
    /// itself an input, so the CMAC reads the *phase* `t / T` on `[0, 1)` (periodic with
    /// period 1); the caller passes `(t mod T) / T`. Period range 0–2 s and step length
    /// −0.1–0.3 m are the pre-training ranges of section 4.1.
    pub(crate) fn cpg() -> CmacConfig {
        CmacConfig::new(
            vec![
                InputSpec::periodic("phase", 0.0, 1.0, 10),
                InputSpec::clipped("period_s", 0.0, 2.0, 10),
                InputSpec::clipped("step_length_m", -0.1, 0.3, 10),
            ],
            6,
            4,
        )
    }

    /// The posture CMAC of sections 3.2 and 4.1: inputs posture p(t), p(t−1), p(t−2) in
    /// radians, resolutions 20, 20 and 5, truncated at ±π/5, 4 layers. The actor has 3
    /// outputs (supporting ankle and both hips); the posture critic uses the same inputs
    /// with 1 output, hence the `outputs` argument.
    pub(crate) fn posture(outputs: usize) -> CmacConfig {
        let limit_rad = PI / 5.0;
        CmacConfig::new(
            vec![
                InputSpec::clipped("posture_rad", -limit_rad, limit_rad, 20),
                InputSpec::clipped("posture_prev_rad", -limit_rad, limit_rad, 20),
                InputSpec::clipped("posture_prev2_rad", -limit_rad, limit_rad, 5),
            ],
            outputs,
            4,
        )
    }

    /// The body height CMAC of section 3.2: inputs step length (−0.1–0.3 m) and body
    /// height (`[min_height_m, max_height_m]`); 1 output for the actor (supporting knee)
    /// and for the critic. The paper gives no resolution or layer count for it; we use
    /// resolution 10 and 4 layers like the CPG.
    pub(crate) fn body_height(min_height_m: f64, max_height_m: f64, outputs: usize) -> CmacConfig {
        CmacConfig::new(
            vec![
                InputSpec::clipped("step_length_m", -0.1, 0.3, 10),
                InputSpec::clipped("body_height_m", min_height_m, max_height_m, 10),
            ],
            outputs,
            4,
        )
    }

    /// The bang-bang posture controller of section 4.3: same inputs and 3 outputs as the
    /// posture CMAC, one layer, low resolution. The paper gives no number; we use 4 cells
    /// on ±π/5 so that the two outer cells are exactly the zones beyond ±π/10 where the
    /// bang-bang action is active.
    pub(crate) fn bang_bang() -> CmacConfig {
        let limit_rad = PI / 5.0;
        CmacConfig::new(
            vec![
                InputSpec::clipped("posture_rad", -limit_rad, limit_rad, 4),
                InputSpec::clipped("posture_prev_rad", -limit_rad, limit_rad, 4),
                InputSpec::clipped("posture_prev2_rad", -limit_rad, limit_rad, 4),
            ],
            3,
            1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    /// The Figure 27 CMAC with a_{0,3} = a_{1,2} = a_{2,2} = 1 and all else 0.
    fn figure27() -> Cmac {
        let mut cmac = Cmac::new(CmacConfig::figure27()).unwrap();
        let mut w = vec![0.0; cmac.num_weights()];
        for (layer, j) in [(0, 3), (1, 2), (2, 2)] {
            w[cmac.cell_of(layer, &[j]).unwrap()] = 1.0;
        }
        cmac.set_weights(&w).unwrap();
        cmac
    }

    fn out1(cmac: &Cmac, x: f64) -> f64 {
        let mut out = [0.0];
        cmac.output(&[x], &mut out).unwrap();
        out[0]
    }

    #[test]
    fn figure27_eq16_box_numbering() {
        let cmac = figure27();
        // x1, x2, x3 at the centres of cells 5, 7, 9: eq. (16) lists, per layer 0, 1, 2,
        // the boxes (2, 2, 1), (3, 2, 2) and (3, 3, 3).
        let expected = [(5.5, [2, 2, 1]), (7.5, [3, 2, 2]), (9.5, [3, 3, 3])];
        for (x, boxes) in expected {
            for (layer, &j) in boxes.iter().enumerate() {
                assert_eq!(
                    cmac.boxes(&[x], layer).unwrap(),
                    vec![j],
                    "x = {x}, layer {layer}"
                );
            }
        }
        // And so eq. (16) with the Figure 27(b) weights: a(x1) = 1/3, a(x2) = 1, a(x3) = 1/3.
        assert_eq!(out1(&cmac, 5.5), 1.0 / 3.0);
        assert_eq!(out1(&cmac, 7.5), 1.0);
        assert_eq!(out1(&cmac, 9.5), 1.0 / 3.0);
    }

    #[test]
    fn figure27_output_curve() {
        let cmac = figure27();
        // Cells 3..=11: 0, 0, 1/3, 2/3, 1, 2/3, 1/3, 0, 0; constant within each cell.
        let expected = [0.0, 0.0, 1.0, 2.0, 3.0, 2.0, 1.0, 0.0, 0.0];
        for (n, &thirds) in expected.iter().enumerate() {
            let cell = 3 + n;
            for frac in [0.0, 0.25, 0.5, 0.99] {
                let a = out1(&cmac, cell as f64 + frac);
                assert!((a - thirds / 3.0).abs() < 1e-15, "cell {cell}: {a}");
            }
        }
        // Cells 0..=2 are zero too.
        assert_eq!(out1(&cmac, 0.0), 0.0);
        assert_eq!(out1(&cmac, 2.9), 0.0);
    }

    #[test]
    fn figure27_learning_at_x2_sets_exactly_its_boxes() {
        // Section 7.1's story: learn at x2 only, starting from zero weights.
        let mut cmac = Cmac::new(CmacConfig::figure27()).unwrap();
        cmac.lms(&[7.5], &[1.0], 1.0).unwrap();
        let mut expected = vec![0.0; cmac.num_weights()];
        for (layer, j) in [(0, 3), (1, 2), (2, 2)] {
            expected[cmac.cell_of(layer, &[j]).unwrap()] = 1.0;
        }
        assert_eq!(cmac.weights(), expected.as_slice());
    }

    #[test]
    fn clipping_reads_end_cells() {
        let cmac = {
            let mut c = Cmac::new(CmacConfig::new(
                vec![InputSpec::clipped("p", -1.0, 1.0, 4)],
                1,
                1,
            ))
            .unwrap();
            c.set_weights(&[10.0, 20.0, 30.0, 40.0]).unwrap();
            c
        };
        assert_eq!(out1(&cmac, -5.0), 10.0);
        assert_eq!(out1(&cmac, -1.0), 10.0);
        assert_eq!(out1(&cmac, -0.6), 10.0);
        assert_eq!(out1(&cmac, -0.4), 20.0);
        assert_eq!(out1(&cmac, 0.0), 30.0);
        assert_eq!(out1(&cmac, 1.0), 40.0);
        assert_eq!(out1(&cmac, 1e300), 40.0);
    }

    #[test]
    fn non_uniform_edges_define_cells() {
        // Fine cells near 0, coarse outside: edges at -0.5, -0.1, 0.1, 0.5 give 5 cells.
        let spec = InputSpec::clipped("p", -1.0, 1.0, 5).with_edges(vec![-0.5, -0.1, 0.1, 0.5]);
        let mut cmac = Cmac::new(CmacConfig::new(vec![spec], 1, 1)).unwrap();
        cmac.set_weights(&[0.0, 1.0, 2.0, 3.0, 4.0]).unwrap();
        for (x, a) in [
            (-0.9, 0.0),
            (-0.5, 1.0),
            (-0.2, 1.0),
            (0.0, 2.0),
            (0.09, 2.0),
            (0.1, 3.0),
            (0.7, 4.0),
            (5.0, 4.0),
        ] {
            assert_eq!(out1(&cmac, x), a, "x = {x}");
        }
    }

    #[test]
    fn custom_shifts_move_box_boundaries() {
        // Two layers, 6 cells. With shifts 0 and 0 both layers have the boxes {0}, {1, 2},
        // {3, 4}, {5}, so training in cell 1 reaches cell 2 at full strength and cell 0 not
        // at all; with the default shifts 0 and 1 (layer 1: {0, 1}, {2, 3}, {4, 5}) each
        // neighbour shares one of the two boxes.
        let spec = InputSpec::clipped("x", 0.0, 6.0, 6);
        let mut same = Cmac::new(
            CmacConfig::new(vec![spec.clone()], 1, 2).with_shifts(vec![vec![0], vec![0]]),
        )
        .unwrap();
        let mut default = Cmac::new(CmacConfig::new(vec![spec], 1, 2)).unwrap();
        same.lms(&[1.5], &[1.0], 1.0).unwrap();
        default.lms(&[1.5], &[1.0], 1.0).unwrap();
        assert_eq!(out1(&same, 0.5), 0.0);
        assert_eq!(out1(&same, 2.5), 1.0);
        assert_eq!(out1(&default, 0.5), 0.5);
        assert_eq!(out1(&default, 2.5), 0.5);
    }

    #[test]
    fn periodic_generalisation_crosses_the_seam() {
        // Period 1, 8 cells, 4 layers: training in the last cell must reach the first
        // cell through the boxes that wrap, exactly as it reaches the cell on its left.
        let mut cmac = Cmac::new(CmacConfig::new(
            vec![InputSpec::periodic("phase", 0.0, 1.0, 8)],
            1,
            4,
        ))
        .unwrap();
        cmac.lms(&[0.95], &[1.0], 1.0).unwrap();
        let after_seam = out1(&cmac, 0.01);
        let before = out1(&cmac, 0.80);
        assert_eq!(after_seam, 0.75);
        assert_eq!(before, 0.75);
        assert_eq!(out1(&cmac, 1.01), after_seam);
        assert_eq!(out1(&cmac, -0.05), 1.0);
        // Three cells away in either direction (cells 2 and 4): one shared layer; four
        // away (cell 3): none.
        assert_eq!(out1(&cmac, 0.26), 0.25);
        assert_eq!(out1(&cmac, 0.51), 0.25);
        assert_eq!(out1(&cmac, 0.40), 0.0);
    }

    #[test]
    fn periodic_with_resolution_not_multiple_of_layers() {
        // The CPG case: 10 cells, 4 layers. Every cell still reads a valid box and
        // outputs repeat with the period.
        let cmac = Cmac::new(test_shapes::cpg()).unwrap();
        assert_eq!(cmac.boxes_per_input(), &[3, 4, 4]);
        assert_eq!(cmac.memory_stats(), (4 * 3 * 4 * 4, 0));
        assert_eq!(cmac.config().memory, Memory::Dense);
    }

    #[test]
    fn paper_configurations_build() {
        let cpg = Cmac::new(test_shapes::cpg()).unwrap();
        assert_eq!((cpg.inputs(), cpg.outputs(), cpg.layers()), (3, 6, 4));
        let posture = Cmac::new(test_shapes::posture(3)).unwrap();
        assert_eq!(
            (posture.inputs(), posture.outputs(), posture.layers()),
            (3, 3, 4)
        );
        let mut out = [0.0; 3];
        // Truncated at ±π/5: a posture of 1 rad reads as π/5.
        let mut posture = posture;
        posture
            .lms(&[PI / 5.0, 0.0, 0.0], &[1.0, 2.0, 3.0], 1.0)
            .unwrap();
        posture.output(&[1.0, 0.0, 0.0], &mut out).unwrap();
        assert!((out[0] - 1.0).abs() < 1e-12 && (out[2] - 3.0).abs() < 1e-12);
        let height = Cmac::new(test_shapes::body_height(0.6, 0.9, 1)).unwrap();
        assert_eq!(height.inputs(), 2);
        let bang = Cmac::new(test_shapes::bang_bang()).unwrap();
        assert_eq!((bang.layers(), bang.table_cells()), (1, 64));
        // The bang-bang zones: beyond ±π/10 lie in the end cells.
        assert_eq!(bang.boxes(&[PI / 10.0 + 1e-9, 0.0, 0.0], 0).unwrap()[0], 3);
        assert_eq!(bang.boxes(&[PI / 10.0 - 1e-9, 0.0, 0.0], 0).unwrap()[0], 2);
    }

    #[test]
    fn vector_outputs_are_independent() {
        let mut cmac = Cmac::new(test_shapes::cpg()).unwrap();
        let x = [0.3, 1.2, 0.1];
        let target = [1.0, -2.0, 3.0, -4.0, 5.0, -6.0];
        cmac.lms(&x, &target, 1.0).unwrap();
        let mut out = [0.0; 6];
        cmac.output(&x, &mut out).unwrap();
        for (o, t) in out.iter().zip(target) {
            assert!((o - t).abs() < 1e-12);
        }
    }

    #[test]
    fn reinforce_moves_towards_y_for_positive_and_away_for_negative() {
        let mut cmac = Cmac::new(CmacConfig::figure27()).unwrap();
        let act = cmac.activate(&[4.0]).unwrap();
        cmac.reinforce(&act, &[1.0], 0.5, 1.0).unwrap();
        let mut out = [0.0];
        cmac.output_at(&act, &mut out).unwrap();
        assert!((out[0] - 0.5).abs() < 1e-15);
        cmac.reinforce(&act, &[1.0], -1.0, 1.0).unwrap();
        cmac.output_at(&act, &mut out).unwrap();
        assert!((out[0] - 0.0).abs() < 1e-15, "{}", out[0]);
    }

    #[test]
    fn fill_weights_sets_constant_output() {
        let mut cmac = Cmac::new(test_shapes::posture(1)).unwrap();
        cmac.fill_weights(-0.25).unwrap();
        let mut out = [0.0];
        cmac.output(&[0.1, -0.2, 0.3], &mut out).unwrap();
        assert_eq!(out[0], -0.25);
        assert!(cmac.fill_weights(f64::NAN).is_err());
    }

    fn err_parameter(e: LearnError) -> String {
        match e {
            LearnError::InvalidParameter { parameter, .. } => parameter,
            other => panic!("expected InvalidParameter, got {other:?}"),
        }
    }

    #[test]
    fn bad_configurations_name_the_parameter() {
        let ok = || {
            CmacConfig::new(
                vec![
                    InputSpec::clipped("a", 0.0, 1.0, 4),
                    InputSpec::clipped("b", 0.0, 1.0, 4),
                ],
                2,
                2,
            )
        };
        let cases: Vec<(CmacConfig, &str)> = vec![
            (
                {
                    let mut c = ok();
                    c.inputs[1].resolution = 0;
                    c
                },
                "inputs[1].resolution",
            ),
            (
                {
                    let mut c = ok();
                    c.inputs[0].max = 0.0;
                    c
                },
                "inputs[0].max",
            ),
            (
                {
                    let mut c = ok();
                    c.inputs[0].max = -1.0;
                    c
                },
                "inputs[0].max",
            ),
            (
                {
                    let mut c = ok();
                    c.inputs[1].min = f64::NAN;
                    c
                },
                "inputs[1].min",
            ),
            (
                {
                    let mut c = ok();
                    c.inputs[1].max = f64::INFINITY;
                    c
                },
                "inputs[1].max",
            ),
            (
                {
                    let mut c = ok();
                    c.layers = 0;
                    c
                },
                "layers",
            ),
            (
                {
                    let mut c = ok();
                    c.layers = MAX_LAYERS + 1;
                    c
                },
                "layers",
            ),
            (
                {
                    let mut c = ok();
                    c.outputs = 0;
                    c
                },
                "outputs",
            ),
            (
                {
                    let mut c = ok();
                    c.inputs.clear();
                    c
                },
                "inputs",
            ),
            (ok().with_shifts(vec![vec![0, 0]]), "shifts"),
            (ok().with_shifts(vec![vec![0, 0], vec![1]]), "shifts[1]"),
            (
                ok().with_shifts(vec![vec![0, 0], vec![1, 2]]),
                "shifts[1][1]",
            ),
            (
                ok().with_memory(Memory::Hashed { cells: 0 }),
                "memory.cells",
            ),
            (
                {
                    let mut c = ok();
                    c.inputs[0].edges = Some(vec![0.5]);
                    c
                },
                "inputs[0].edges",
            ),
            (
                {
                    let mut c = ok();
                    c.inputs[0].edges = Some(vec![0.5, 0.4, 0.6]);
                    c
                },
                "inputs[0].edges[1]",
            ),
            (
                {
                    let mut c = ok();
                    c.inputs[0].edges = Some(vec![0.0, 0.4, 0.6]);
                    c
                },
                "inputs[0].edges[0]",
            ),
            (
                CmacConfig::new(vec![InputSpec::clipped("big", 0.0, 1.0, 1 << 20); 3], 1, 1)
                    .with_memory(Memory::Dense),
                "memory",
            ),
            (
                CmacConfig::new(vec![InputSpec::clipped("huge", 0.0, 1.0, 1 << 30); 3], 1, 1),
                "inputs",
            ),
        ];
        for (config, parameter) in cases {
            assert_eq!(err_parameter(Cmac::new(config).unwrap_err()), parameter);
        }
    }

    #[test]
    fn bad_runtime_arguments_are_errors_and_leave_weights_alone() {
        let mut cmac = Cmac::new(test_shapes::cpg()).unwrap();
        cmac.fill_weights(0.5).unwrap();
        let before = cmac.weights().to_vec();
        let x = [0.1, 1.0, 0.0];
        let mut out = [0.0; 6];
        assert!(matches!(
            cmac.output(&[0.1, 1.0], &mut out),
            Err(LearnError::WrongLength { argument: "x", .. })
        ));
        assert!(matches!(
            cmac.output(&x, &mut out[..5]),
            Err(LearnError::WrongLength {
                argument: "out",
                ..
            })
        ));
        assert!(matches!(
            cmac.activate(&[0.1, f64::NAN, 0.0]),
            Err(LearnError::NotFinite {
                argument: "x",
                index: 1,
                ..
            })
        ));
        assert!(matches!(
            cmac.activate(&[f64::INFINITY, 1.0, 0.0]),
            Err(LearnError::NotFinite {
                argument: "x",
                index: 0,
                ..
            })
        ));
        let mut target = [1.0; 6];
        target[4] = f64::NAN;
        assert!(matches!(
            cmac.lms(&x, &target, 1.0),
            Err(LearnError::NotFinite {
                argument: "target",
                index: 4,
                ..
            })
        ));
        assert!(matches!(
            cmac.lms(&x, &[1.0; 5], 1.0),
            Err(LearnError::WrongLength {
                argument: "target",
                ..
            })
        ));
        assert!(matches!(
            cmac.lms(&x, &[1.0; 6], f64::NAN),
            Err(LearnError::NotFinite {
                argument: "alpha",
                ..
            })
        ));
        assert_eq!(
            err_parameter(cmac.lms(&x, &[1.0; 6], -1.0).unwrap_err()),
            "alpha"
        );
        let act = cmac.activate(&x).unwrap();
        assert!(matches!(
            cmac.reinforce(&act, &[1.0; 6], f64::NAN, 1.0),
            Err(LearnError::NotFinite {
                argument: "r_hat",
                ..
            })
        ));
        assert!(matches!(
            cmac.reinforce(&act, &[f64::NAN; 6], 1.0, 1.0),
            Err(LearnError::NotFinite { argument: "y", .. })
        ));
        assert!(matches!(
            cmac.reinforce(&act, &[1e308; 6], 1e308, 1.0),
            Err(LearnError::WeightOverflow { .. })
        ));
        // An activation from a CMAC of another shape.
        let other = Cmac::new(CmacConfig::figure27()).unwrap();
        let foreign = other.activate(&[1.0]).unwrap();
        assert_eq!(
            err_parameter(cmac.reinforce(&foreign, &[1.0; 6], 1.0, 1.0).unwrap_err()),
            "act"
        );
        assert_eq!(
            err_parameter(cmac.output_at(&foreign, &mut out).unwrap_err()),
            "act"
        );
        assert!(cmac.set_weights(&before[1..]).is_err());
        let mut nan_weights = before.clone();
        nan_weights[7] = f64::NAN;
        assert!(matches!(
            cmac.set_weights(&nan_weights),
            Err(LearnError::NotFinite {
                argument: "weights",
                index: 7,
                ..
            })
        ));
        assert_eq!(err_parameter(cmac.boxes(&x, 4).unwrap_err()), "layer");
        assert_eq!(
            err_parameter(cmac.cell_of(0, &[3, 0, 0]).unwrap_err()),
            "boxes[0]"
        );
        assert_eq!(cmac.weights(), before.as_slice());
    }

    #[test]
    fn hashed_memory_counts_collisions() {
        // 4 inputs at resolution 10, 4 layers: 4 × 4^4 = 1024 boxes squeezed into 64 cells.
        let inputs = vec![InputSpec::clipped("u", 0.0, 1.0, 10); 4];
        let mut hashed = Cmac::new(
            CmacConfig::new(inputs.clone(), 2, 4).with_memory(Memory::Hashed { cells: 64 }),
        )
        .unwrap();
        let dense = Cmac::new(CmacConfig::new(inputs, 2, 4)).unwrap();
        assert_eq!(dense.config().memory, Memory::Dense);
        assert_eq!(hashed.memory_stats(), (64, 0));
        assert_eq!(hashed.num_weights(), 128);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..500 {
            let x: Vec<f64> = (0..4).map(|_| rng.random::<f64>()).collect();
            hashed.lms(&x, &[1.0, -1.0], 0.5).unwrap();
        }
        let (cells, collisions) = hashed.memory_stats();
        assert_eq!(cells, 64);
        // Far more distinct boxes were trained than there are cells.
        assert!(
            collisions > 32 && collisions <= 64,
            "collisions {collisions}"
        );
        // A hashed CMAC still reaches its target at a point with alpha = 1.
        let x = [0.3, 0.6, 0.9, 0.1];
        hashed.lms(&x, &[2.0, 3.0], 1.0).unwrap();
        let mut out = [0.0; 2];
        hashed.output(&x, &mut out).unwrap();
        assert!(
            (out[0] - 2.0).abs() < 1e-9 && (out[1] - 3.0).abs() < 1e-9,
            "{out:?}"
        );
    }

    #[test]
    fn auto_memory_hashes_large_tables() {
        let inputs = vec![InputSpec::clipped("u", 0.0, 1.0, 100); 4];
        let cmac = Cmac::new(CmacConfig::new(inputs, 2, 4)).unwrap();
        assert_eq!(
            cmac.config().memory,
            Memory::Hashed {
                cells: AUTO_DENSE_MAX_WEIGHTS / 2
            }
        );
        assert_eq!(cmac.num_weights(), AUTO_DENSE_MAX_WEIGHTS);
    }

    #[test]
    fn serde_round_trip_is_bit_identical() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for memory in [Memory::Dense, Memory::Hashed { cells: 50 }] {
            let mut cmac = Cmac::new(test_shapes::cpg().with_memory(memory)).unwrap();
            for _ in 0..300 {
                let x = [
                    rng.random::<f64>(),
                    2.0 * rng.random::<f64>(),
                    rng.random::<f64>() * 0.4 - 0.1,
                ];
                let target: Vec<f64> = (0..6).map(|_| (rng.random::<f64>() - 0.5) * 1e-3).collect();
                cmac.lms(&x, &target, 0.37).unwrap();
            }
            let json = serde_json::to_string(&cmac).unwrap();
            let back: Cmac = serde_json::from_str(&json).unwrap();
            assert_eq!(back, cmac);
            assert_eq!(back.memory_stats(), cmac.memory_stats());
            for (a, b) in back.weights().iter().zip(cmac.weights()) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
        }
        // Awkward values that naive decimal parsing gets wrong by an ulp.
        let mut cmac = Cmac::new(CmacConfig::figure27()).unwrap();
        let mut w: Vec<f64> = (0..cmac.num_weights())
            .map(|i| (i as f64 + 0.1).powi(-7) * 1.0e-300_f64.powf(0.9))
            .collect();
        w[0] = f64::MIN_POSITIVE;
        w[1] = 5e-324;
        w[2] = f64::MAX;
        w[3] = 0.1 + 0.2;
        cmac.set_weights(&w).unwrap();
        let back: Cmac = serde_json::from_str(&serde_json::to_string(&cmac).unwrap()).unwrap();
        assert_eq!(back, cmac);
    }

    #[test]
    fn deserialising_rejects_inconsistent_state() {
        let cmac = Cmac::new(CmacConfig::figure27()).unwrap();
        let mut json: serde_json::Value = serde_json::to_value(&cmac).unwrap();
        json["weights"].as_array_mut().unwrap().pop();
        assert!(serde_json::from_value::<Cmac>(json).is_err());
        let mut json: serde_json::Value = serde_json::to_value(&cmac).unwrap();
        json["config"]["layers"] = serde_json::json!(0);
        assert!(serde_json::from_value::<Cmac>(json).is_err());
    }

    /// LMS on f(x, y) = sin x cos y over [0, π]², 20 × 20 cells, 8 layers, trained on
    /// seeded uniform samples and measured on 2 000 fresh uniform points (so the error
    /// includes the quantisation to 20 cells, about 0.03 RMS by itself).
    fn sin_cos_rms(shifts: Option<Vec<Vec<usize>>>, alpha: f64, samples: usize) -> (f64, f64) {
        let inputs = vec![
            InputSpec::clipped("x", 0.0, PI, 20),
            InputSpec::clipped("y", 0.0, PI, 20),
        ];
        let mut config = CmacConfig::new(inputs, 1, 8);
        config.shifts = shifts;
        let mut cmac = Cmac::new(config).unwrap();
        let f = |x: f64, y: f64| x.sin() * y.cos();
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        let rms = |cmac: &Cmac, rng: &mut ChaCha8Rng| {
            let n = 2000;
            let mut sum = 0.0;
            for _ in 0..n {
                let (x, y) = (rng.random::<f64>() * PI, rng.random::<f64>() * PI);
                let mut out = [0.0];
                cmac.output(&[x, y], &mut out).unwrap();
                sum += (out[0] - f(x, y)).powi(2);
            }
            (sum / n as f64).sqrt()
        };
        let initial = rms(&cmac, &mut rng);
        for _ in 0..samples {
            let (x, y) = (rng.random::<f64>() * PI, rng.random::<f64>() * PI);
            cmac.lms(&[x, y], &[f(x, y)], alpha).unwrap();
        }
        (initial, rms(&cmac, &mut rng))
    }

    /// Default (Albus, diagonal) shifts: 10 000 samples at alpha = 0.1 give RMS 0.048.
    #[test]
    fn lms_learns_sin_cos_default_shifts() {
        let (initial, trained) = sin_cos_rms(None, 0.1, 10_000);
        eprintln!("sin x cos y, 20 x 20 cells, 8 layers, 10 000 LMS samples: RMS {trained:.4} (from {initial:.4})");
        assert!(initial > 0.3, "initial {initial}");
        assert!(trained < 0.05, "trained RMS error {trained}");
    }

    /// Shifts (i, 3i mod 8) avoid the diagonal alignment of the default and generalise
    /// better in 2-D: 5 000 samples at alpha = 0.2 give RMS ≈ 0.041.
    #[test]
    fn lms_learns_sin_cos_displaced_shifts() {
        let shifts = (0..8).map(|i| vec![i, (3 * i) % 8]).collect();
        let (initial, trained) = sin_cos_rms(Some(shifts), 0.2, 5_000);
        assert!(initial > 0.3, "initial {initial}");
        assert!(trained < 0.045, "trained RMS error {trained}");
    }

    fn arbitrary_cmac() -> impl Strategy<Value = (Cmac, u64)> {
        (
            1usize..4,
            1usize..6,
            1usize..4,
            proptest::bool::ANY,
            any::<u64>(),
        )
            .prop_map(|(inputs, layers, outputs, periodic, seed)| {
                let specs = (0..inputs)
                    .map(|d| {
                        let res = 3 + (seed as usize >> (d * 3)) % 9;
                        if periodic && d == 0 {
                            InputSpec::periodic("t", 0.0, 2.0, res)
                        } else {
                            InputSpec::clipped("u", -1.0, 1.0, res)
                        }
                    })
                    .collect();
                let mut cmac = Cmac::new(CmacConfig::new(specs, outputs, layers)).unwrap();
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let w: Vec<f64> = (0..cmac.num_weights())
                    .map(|_| rng.random::<f64>() * 4.0 - 2.0)
                    .collect();
                cmac.set_weights(&w).unwrap();
                (cmac, seed)
            })
    }

    fn point(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
        (0..n).map(|_| rng.random::<f64>() * 3.0 - 1.5).collect()
    }

    proptest! {
        #[test]
        fn output_stays_within_weight_range((cmac, seed) in arbitrary_cmac()) {
            let (lo, hi) = cmac.weights().iter().fold((f64::MAX, f64::MIN), |(l, h), &w| (l.min(w), h.max(w)));
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 1);
            let mut out = vec![0.0; cmac.outputs()];
            for _ in 0..20 {
                cmac.output(&point(&mut rng, cmac.inputs()), &mut out).unwrap();
                for &o in &out {
                    // Summing then dividing can round by an ulp or so past the bound.
                    prop_assert!(o >= lo - 1e-12 && o <= hi + 1e-12, "{o} outside [{lo}, {hi}]");
                }
            }
        }

        #[test]
        fn one_lms_step_with_alpha_one_reaches_target((cmac, seed) in arbitrary_cmac()) {
            let mut cmac = cmac;
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 2);
            let x = point(&mut rng, cmac.inputs());
            let target: Vec<f64> = (0..cmac.outputs()).map(|_| rng.random::<f64>() * 10.0 - 5.0).collect();
            cmac.lms(&x, &target, 1.0).unwrap();
            let mut out = vec![0.0; cmac.outputs()];
            cmac.output(&x, &mut out).unwrap();
            for (o, t) in out.iter().zip(&target) {
                prop_assert!((o - t).abs() < 1e-12, "{o} vs {t}");
            }
        }

        #[test]
        fn training_leaves_points_sharing_no_box_unchanged((cmac, seed) in arbitrary_cmac()) {
            let mut cmac = cmac;
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 3);
            let x = point(&mut rng, cmac.inputs());
            let act = cmac.activate(&x).unwrap();
            let others: Vec<Vec<f64>> = (0..30).map(|_| point(&mut rng, cmac.inputs())).collect();
            let mut before = vec![vec![0.0; cmac.outputs()]; others.len()];
            for (p, b) in others.iter().zip(before.iter_mut()) {
                cmac.output(p, b).unwrap();
            }
            let target: Vec<f64> = (0..cmac.outputs()).map(|_| rng.random::<f64>() * 10.0 - 5.0).collect();
            cmac.lms(&x, &target, 0.8).unwrap();
            let mut after = vec![0.0; cmac.outputs()];
            for (p, b) in others.iter().zip(&before) {
                let other = cmac.activate(p).unwrap();
                cmac.output(p, &mut after).unwrap();
                if !act.shares_box_with(&other) {
                    // Bit-identical, not merely close.
                    prop_assert_eq!(&after, b);
                }
            }
        }

        #[test]
        fn periodic_input_repeats_with_its_period(t in -10.0f64..10.0, u in -1.0f64..1.0, k in -3i32..4, seed in any::<u64>()) {
            let config = CmacConfig::new(vec![InputSpec::periodic("t", 0.5, 2.5, 10), InputSpec::clipped("u", -1.0, 1.0, 7)], 2, 4);
            let mut cmac = Cmac::new(config).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let w: Vec<f64> = (0..cmac.num_weights()).map(|_| rng.random::<f64>()).collect();
            cmac.set_weights(&w).unwrap();
            let period = 2.0;
            let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
            cmac.output(&[t, u], &mut a).unwrap();
            cmac.output(&[t + k as f64 * period, u], &mut b).unwrap();
            prop_assert_eq!(a, b);
        }
    }
}

#[cfg(test)]
mod periodic_shift_tests {
    use super::*;

    /// The output profile around `x0` after one LMS step to 1 there, from zero weights.
    fn profile(shifts: Option<Vec<usize>>, x0: f64) -> Vec<f64> {
        let spec = InputSpec::periodic("phase", 0.0, 1.0, 10);
        let mut config = CmacConfig::new(vec![spec], 1, 4);
        if let Some(s) = shifts {
            config = config.with_shifts(s.into_iter().map(|v| vec![v]).collect());
        }
        let mut cmac = Cmac::new(config).unwrap();
        cmac.lms(&[x0], &[1.0], 1.0).unwrap();
        (0..10)
            .map(|k| {
                let mut out = [0.0];
                cmac.output(&[(x0 + k as f64 / 10.0).rem_euclid(1.0)], &mut out)
                    .unwrap();
                out[0]
            })
            .collect()
    }

    #[test]
    fn balanced_shifts_represent_both_halves_of_the_period_alike() {
        assert_eq!(balanced_periodic_shifts(10, 4), vec![0, 3, 5, 8]);
        assert_eq!(balanced_periodic_shifts(12, 4), vec![0, 3, 6, 9]);
        let balanced = Some(balanced_periodic_shifts(10, 4));
        let mut uniform_differs = false;
        for c in 0..10 {
            let x0 = (c as f64 + 0.5) / 10.0;
            let x1 = (x0 + 0.5).rem_euclid(1.0);
            assert_eq!(
                profile(balanced.clone(), x0),
                profile(balanced.clone(), x1),
                "cell {c}"
            );
            uniform_differs |= profile(None, x0) != profile(None, x1);
        }
        assert!(
            uniform_differs,
            "with the default shifts the short boxes sit in one half of the period"
        );
    }

    #[test]
    fn periodic_shifts_may_reach_the_resolution_but_clipped_ones_not_the_layers() {
        let periodic = CmacConfig::new(vec![InputSpec::periodic("p", 0.0, 1.0, 10)], 1, 4);
        assert!(Cmac::new(
            periodic
                .clone()
                .with_shifts(vec![vec![0], vec![3], vec![5], vec![9]])
        )
        .is_ok());
        assert!(
            Cmac::new(periodic.with_shifts(vec![vec![0], vec![3], vec![5], vec![10]])).is_err()
        );
        let clipped = CmacConfig::new(vec![InputSpec::clipped("x", 0.0, 1.0, 10)], 1, 4);
        assert!(Cmac::new(clipped.with_shifts(vec![vec![0], vec![1], vec![2], vec![4]])).is_err());
    }
}
