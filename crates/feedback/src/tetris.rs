//! Tetris as a placement-level environment ([`Tetris`]), with the Dellacherie and Bertsekas-Ioffe
//! features and the hand-tuned Dellacherie player.
//!
//! - **Board**: `width` x `height` cells (10 x 20 standard, 10 x 10 the small variant), width at most 14.
//! - **Pieces**: the 7 tetrominoes, drawn uniformly and independently from the episode's seed.
//! - **Actions**: `rotation * width + column`: put the current piece in that rotation with its leftmost cell
//!   in that column and drop it straight down ("simplified Tetris": no sliding). Only placements that fit
//!   inside the walls are legal: 9 for O, 17 for I, S and Z, 34 for L, J and T on width 10.
//! - **Observation**: the board (one bit per cell, row 0 at the bottom) and the current piece.
//! - **Reward**: lines cleared by the placement.
//! - **Start**: an empty board and a drawn piece.
//! - **Episode end**: `terminated` when a piece comes to rest with a cell above the top row (game over);
//!   `truncated` after `max_placements` placements, if set.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::env::{Env, Transition};
use crate::error::{Error, Result, param};

/// The seven tetrominoes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Piece {
    /// The square.
    O,
    /// The bar.
    I,
    /// S.
    S,
    /// Z.
    Z,
    /// T.
    T,
    /// L.
    L,
    /// J.
    J,
}

impl Piece {
    /// All pieces, in draw order.
    pub const ALL: [Piece; 7] = [Piece::O, Piece::I, Piece::S, Piece::Z, Piece::T, Piece::L, Piece::J];

    /// The distinct rotations, each as four `(x, y)` cells with the lowest x and y at 0.
    pub fn rotations(self) -> &'static [[(u8, u8); 4]] {
        match self {
            Piece::O => &[[(0, 0), (1, 0), (0, 1), (1, 1)]],
            Piece::I => &[[(0, 0), (1, 0), (2, 0), (3, 0)], [(0, 0), (0, 1), (0, 2), (0, 3)]],
            Piece::S => &[[(0, 0), (1, 0), (1, 1), (2, 1)], [(1, 0), (1, 1), (0, 1), (0, 2)]],
            Piece::Z => &[[(1, 0), (2, 0), (0, 1), (1, 1)], [(0, 0), (0, 1), (1, 1), (1, 2)]],
            Piece::T => &[
                [(0, 0), (1, 0), (2, 0), (1, 1)],
                [(1, 0), (1, 1), (1, 2), (0, 1)],
                [(1, 0), (0, 1), (1, 1), (2, 1)],
                [(0, 0), (0, 1), (0, 2), (1, 1)],
            ],
            Piece::L => &[
                [(0, 0), (1, 0), (2, 0), (2, 1)],
                [(0, 0), (1, 0), (1, 1), (1, 2)],
                [(0, 0), (0, 1), (1, 1), (2, 1)],
                [(0, 0), (0, 1), (0, 2), (1, 2)],
            ],
            Piece::J => &[
                [(0, 0), (1, 0), (2, 0), (0, 1)],
                [(0, 0), (1, 0), (0, 1), (0, 2)],
                [(0, 1), (1, 1), (2, 1), (2, 0)],
                [(1, 0), (1, 1), (1, 2), (0, 2)],
            ],
        }
    }
}

/// A board: one `u16` per row (bit `x` = column `x`), row 0 at the bottom.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Board {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// The rows.
    pub rows: Vec<u16>,
}

impl Board {
    /// An empty board.
    pub fn empty(width: usize, height: usize) -> Self {
        Self { width, height, rows: vec![0; height] }
    }

    fn full_row(&self) -> u16 {
        ((1u32 << self.width) - 1) as u16
    }

    /// Whether a cell is filled (cells outside the board read as empty above and filled elsewhere).
    pub fn filled(&self, x: usize, y: usize) -> bool {
        self.rows.get(y).is_some_and(|r| r >> x & 1 == 1)
    }

    /// Height of each column (one above its highest filled cell).
    pub fn heights(&self) -> Vec<usize> {
        (0..self.width)
            .map(|x| (0..self.height).rev().find(|&y| self.filled(x, y)).map_or(0, |y| y + 1))
            .collect()
    }
}

/// The board after a placement, before the next piece, with what the features need.
#[derive(Clone, Debug, PartialEq)]
pub struct Afterstate {
    /// The board after lines were cleared.
    pub board: Board,
    /// Lines cleared.
    pub lines: usize,
    /// Row of the piece's lowest cell where it came to rest.
    pub landing_row: usize,
    /// Height of the piece in this rotation.
    pub piece_height: usize,
    /// Cells of the piece that were in cleared lines.
    pub piece_cells_cleared: usize,
    /// The piece stuck out above the top: the game is over.
    pub game_over: bool,
}

/// Places `piece` in `rotation` at `column` on `board`. `None` when the placement does not fit the walls.
pub fn place(board: &Board, piece: Piece, rotation: usize, column: usize) -> Option<Afterstate> {
    place_on(board, &board.heights(), piece, rotation, column)
}

/// [`place`] with the board's column heights already computed ([`Board::heights`]): a player scoring every
/// placement of a piece computes them once, not once per placement.
pub fn place_on(
    board: &Board,
    heights: &[usize],
    piece: Piece,
    rotation: usize,
    column: usize,
) -> Option<Afterstate> {
    let cells = piece.rotations().get(rotation)?;
    let pw = cells.iter().map(|c| c.0 as usize).max().unwrap_or(0) + 1;
    let ph = cells.iter().map(|c| c.1 as usize).max().unwrap_or(0) + 1;
    if column + pw > board.width {
        return None;
    }
    if heights.len() != board.width {
        return None;
    }
    // The piece rests where its lowest cell in some column meets that column's stack.
    let mut landing = 0usize;
    for dx in 0..pw {
        let bottom = cells.iter().filter(|c| c.0 as usize == dx).map(|c| c.1 as usize).min().unwrap_or(0);
        landing = landing.max(heights[column + dx].saturating_sub(bottom));
    }
    // The piece comes from above, so the column tops decide where it stops (it cannot pass an overhang).
    let mut rows = board.rows.clone();
    rows.resize(board.height + ph + 4, 0);
    for c in cells {
        rows[landing + c.1 as usize] |= 1 << (column + c.0 as usize);
    }
    let game_over = landing + ph > board.height;
    let full = board.full_row();
    let mut kept = Vec::with_capacity(rows.len());
    let (mut lines, mut piece_cells_cleared) = (0, 0);
    for (y, &r) in rows.iter().enumerate() {
        if r == full {
            lines += 1;
            piece_cells_cleared += cells.iter().filter(|c| landing + c.1 as usize == y).count();
        } else {
            kept.push(r);
        }
    }
    kept.resize(board.height, 0);
    Some(Afterstate {
        board: Board { width: board.width, height: board.height, rows: kept },
        lines,
        landing_row: landing,
        piece_height: ph,
        piece_cells_cleared,
        game_over,
    })
}

/// Draws `board` as text with a placement's cells marked `@` (filled cells `#`, empty `.`), the piece of
/// `rotation` at `column` resting with its lowest row at `landing_row` (rows above the top are drawn too).
pub fn render_placement(
    board: &Board,
    piece: Piece,
    rotation: usize,
    column: usize,
    landing_row: usize,
) -> String {
    let cells = piece.rotations().get(rotation).copied().unwrap_or_default();
    let marked = |x: usize, y: usize| {
        cells.iter().any(|c| column + c.0 as usize == x && landing_row + c.1 as usize == y)
    };
    let top = cells.iter().map(|c| landing_row + c.1 as usize + 1).max().unwrap_or(0).max(board.height);
    let mut out = String::new();
    for y in (0..top).rev() {
        out.push(if y >= board.height { ' ' } else { '|' });
        for x in 0..board.width {
            out.push(if marked(x, y) {
                '@'
            } else if y < board.height && board.filled(x, y) {
                '#'
            } else if y < board.height {
                '.'
            } else {
                ' '
            });
        }
        out.push(if y >= board.height { ' ' } else { '|' });
        out.push('\n');
    }
    out.push('+');
    out.push_str(&"-".repeat(board.width));
    out.push_str("+\n");
    out
}

/// Dellacherie's six features of an afterstate: landing height, eroded piece cells, row transitions,
/// column transitions, holes, cumulative wells.
pub fn dellacherie_features(a: &Afterstate) -> [f64; 6] {
    let b = &a.board;
    let w = b.width;
    let full = b.full_row() as u32;
    let landing = a.landing_row as f64 + (a.piece_height as f64 - 1.0) / 2.0;
    let eroded = (a.lines * a.piece_cells_cleared) as f64;
    // Walls count as filled: a row's bits with a filled bit on each side.
    let mut row_t = 0u32;
    for &r in &b.rows {
        let with_walls = ((r as u32) << 1) | 1 | (1 << (w + 1));
        row_t += ((with_walls ^ (with_walls >> 1)) & ((1 << (w + 1)) - 1)).count_ones();
    }
    // The floor counts as filled.
    let mut col_t = (!(b.rows[0] as u32) & full).count_ones();
    for y in 1..b.height {
        col_t += ((b.rows[y] ^ b.rows[y - 1]) as u32 & full).count_ones();
    }
    let mut holes = 0u32;
    let mut covered = 0u32;
    for &r in b.rows.iter().rev() {
        holes += (covered & !(r as u32) & full).count_ones();
        covered |= r as u32;
    }
    // Wells are open from above: scan each column down to its first filled cell.
    let mut wells = 0u32;
    for x in 0..w {
        let mut run = 0;
        for y in (0..b.height).rev() {
            if b.filled(x, y) {
                break;
            }
            let left = x == 0 || b.filled(x - 1, y);
            let right = x + 1 == w || b.filled(x + 1, y);
            if left && right {
                run += 1;
                wells += run;
            } else {
                run = 0;
            }
        }
    }
    [landing, eroded, row_t as f64, col_t as f64, holes as f64, wells as f64]
}

/// Dellacherie's score of features from [`dellacherie_features`]: the weighted sum, minus 10⁹ for a placement
/// that ends the game.
pub fn dellacherie_score_of(features: &[f64; 6], game_over: bool) -> f64 {
    features.iter().zip(DELLACHERIE_WEIGHTS).map(|(x, w)| x * w).sum::<f64>()
        - if game_over { 1e9 } else { 0.0 }
}

/// Dellacherie's hand-tuned weights for [`dellacherie_features`].
pub const DELLACHERIE_WEIGHTS: [f64; 6] = [-1.0, 1.0, -1.0, -1.0, -4.0, -1.0];

/// Bertsekas and Ioffe's features: each column height, each |difference| of adjacent heights, the maximum
/// height, the number of holes, and a constant 1 (22 values on width 10).
pub fn bertsekas_ioffe_features(board: &Board) -> Vec<f64> {
    let h = board.heights();
    let mut f: Vec<f64> = h.iter().map(|&x| x as f64).collect();
    f.extend(h.windows(2).map(|p| p[0].abs_diff(p[1]) as f64));
    f.push(h.iter().copied().max().unwrap_or(0) as f64);
    let holes: usize = (0..board.width).map(|x| (0..h[x]).filter(|&y| !board.filled(x, y)).count()).sum();
    f.push(holes as f64);
    f.push(1.0);
    f
}

/// What the agent sees.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct TetrisObs {
    /// The board.
    pub board: Board,
    /// The piece to place.
    pub piece: Piece,
}

/// The Tetris environment (see the module documentation).
#[derive(Clone, Debug)]
pub struct Tetris {
    board: Board,
    /// Column heights of `board`, kept with it.
    heights: Vec<usize>,
    piece: Piece,
    rng: Xoshiro256PlusPlus,
    started: bool,
    over: bool,
    placements: u64,
    lines: u64,
    /// Truncate after this many placements.
    pub max_placements: Option<u64>,
}

impl Tetris {
    /// A `width` x `height` game (width 4..=14, height 4..=64).
    pub fn new(width: usize, height: usize) -> Result<Self> {
        if !(4..=14).contains(&width) {
            return Err(param("width", format!("{width}; use 4..=14 columns (10 is standard)")));
        }
        if !(4..=64).contains(&height) {
            return Err(param("height", format!("{height}; use 4..=64 rows (20 standard, 10 small)")));
        }
        Ok(Self::sized(width, height))
    }

    /// The standard 10 x 20 game.
    pub fn standard() -> Self {
        Self::sized(10, 20)
    }

    fn sized(width: usize, height: usize) -> Self {
        Self {
            board: Board::empty(width, height),
            heights: vec![0; width],
            piece: Piece::O,
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            started: false,
            over: false,
            placements: 0,
            lines: 0,
            max_placements: None,
        }
    }

    /// The board.
    pub fn board(&self) -> &Board {
        &self.board
    }

    /// The current piece.
    pub fn piece(&self) -> Piece {
        self.piece
    }

    /// Lines cleared this episode.
    pub fn lines(&self) -> u64 {
        self.lines
    }

    /// Placements made this episode.
    pub fn placements(&self) -> u64 {
        self.placements
    }

    /// The afterstate of a legal action (None when illegal).
    pub fn afterstate(&self, action: usize) -> Option<Afterstate> {
        let w = self.board.width;
        place_on(&self.board, &self.heights, self.piece, action / w, action % w)
    }

    fn observe(&self) -> TetrisObs {
        TetrisObs { board: self.board.clone(), piece: self.piece }
    }

    fn draw(&mut self) {
        self.piece = Piece::ALL[self.rng.random_range(0..7)];
    }
}

impl Env for Tetris {
    type Obs = TetrisObs;

    fn reset(&mut self, seed: u64) -> TetrisObs {
        self.board = Board::empty(self.board.width, self.board.height);
        self.heights = vec![0; self.board.width];
        self.rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        self.started = true;
        self.over = false;
        self.placements = 0;
        self.lines = 0;
        self.draw();
        self.observe()
    }

    fn step(&mut self, action: usize) -> Result<Transition<TetrisObs>> {
        if !self.started {
            return Err(Error::NotReset);
        }
        if self.over {
            return Err(Error::EpisodeOver);
        }
        let Some(after) = (action < self.n_actions()).then(|| self.afterstate(action)).flatten() else {
            return Err(Error::IllegalAction { action, legal: self.legal_actions().len() });
        };
        self.placements += 1;
        let terminated = after.game_over;
        let reward = if terminated { 0.0 } else { after.lines as f64 };
        if !terminated {
            self.board = after.board;
            self.heights = self.board.heights();
            self.lines += after.lines as u64;
            self.draw();
        }
        let truncated = !terminated && self.max_placements.is_some_and(|m| self.placements >= m);
        self.over = terminated || truncated;
        Ok(Transition { obs: self.observe(), reward, terminated, truncated, duration: 1.0 })
    }

    fn legal_actions(&self) -> Vec<usize> {
        if self.over || !self.started {
            return Vec::new();
        }
        let w = self.board.width;
        let mut out = Vec::with_capacity(34);
        for (r, cells) in self.piece.rotations().iter().enumerate() {
            let pw = cells.iter().map(|c| c.0 as usize).max().unwrap_or(0) + 1;
            out.extend((0..=w - pw).map(|c| r * w + c));
        }
        out
    }

    fn n_actions(&self) -> usize {
        4 * self.board.width
    }

    fn name(&self) -> String {
        format!("tetris {}x{}", self.board.width, self.board.height)
    }
}

/// A Tetris player that scores each legal placement's afterstate.
pub trait TetrisPlayer {
    /// The chosen action.
    fn choose(&mut self, game: &Tetris) -> Option<usize>;
}

/// Dellacherie's player: the placement of highest `DELLACHERIE_WEIGHTS · features` (ties: the first).
#[derive(Clone, Debug, Default)]
pub struct Dellacherie;

impl TetrisPlayer for Dellacherie {
    fn choose(&mut self, game: &Tetris) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for a in game.legal_actions() {
            let Some(after) = game.afterstate(a) else { continue };
            let v = dellacherie_score_of(&dellacherie_features(&after), after.game_over);
            if best.is_none_or(|(_, bv)| v > bv) {
                best = Some((a, v));
            }
        }
        best.map(|(a, _)| a)
    }
}

/// Uniformly random legal placements, from its own seeded stream.
#[derive(Clone, Debug)]
pub struct RandomPlayer {
    rng: Xoshiro256PlusPlus,
}

impl RandomPlayer {
    /// A random player with its own seed.
    pub fn new(seed: u64) -> Self {
        Self { rng: Xoshiro256PlusPlus::seed_from_u64(seed) }
    }
}

impl TetrisPlayer for RandomPlayer {
    fn choose(&mut self, game: &Tetris) -> Option<usize> {
        let legal = game.legal_actions();
        (!legal.is_empty()).then(|| legal[self.rng.random_range(0..legal.len())])
    }
}

/// One game's result.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GameResult {
    /// Lines cleared.
    pub lines: u64,
    /// Pieces placed.
    pub placements: u64,
    /// Whether the game was cut at the placement limit.
    pub truncated: bool,
}

/// Plays one game from `seed` to its end.
pub fn play(game: &mut Tetris, player: &mut dyn TetrisPlayer, seed: u64) -> Result<GameResult> {
    let episode = crate::env::run_episode(game, seed, |g, _| player.choose(g))?;
    Ok(GameResult { lines: game.lines(), placements: game.placements(), truncated: episode.truncated })
}
