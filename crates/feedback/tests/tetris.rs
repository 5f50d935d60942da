//! Tetris: placements, features, the Dellacherie player, determinism and conformance.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_feedback::*;
use proptest::prelude::*;

fn board(rows: &[&str]) -> Board {
    // Top row first, `#` filled.
    let width = rows[0].len();
    let mut b = Board::empty(width, rows.len());
    for (i, r) in rows.iter().enumerate() {
        let y = rows.len() - 1 - i;
        for (x, ch) in r.chars().enumerate() {
            if ch == '#' {
                b.rows[y] |= 1 << x;
            }
        }
    }
    b
}

#[test]
fn placement_counts_are_the_standard_ones() {
    let mut game = Tetris::standard();
    for seed in 0..200 {
        game.reset(seed);
        let expected = match game.piece() {
            Piece::O => 9,
            Piece::I | Piece::S | Piece::Z => 17,
            _ => 34,
        };
        assert_eq!(game.legal_actions().len(), expected, "{:?}", game.piece());
    }
}

#[test]
fn pieces_land_on_the_stack_and_lines_clear() {
    let b = board(&["....", "....", "#...", "###."]);
    // A vertical I in the last column fills the bottom row: one line.
    let a = place(&b, Piece::I, 1, 3).unwrap();
    assert_eq!(a.lines, 1);
    assert_eq!(a.landing_row, 0);
    assert_eq!(a.piece_cells_cleared, 1);
    assert_eq!(a.board.rows[0], 0b1001, "the rows above moved down");
    // An O on column 0 rests on the # at height 2.
    let a = place(&b, Piece::O, 0, 0).unwrap();
    assert_eq!(a.landing_row, 2);
    assert!(!a.game_over, "it fills rows 2 and 3 of the 4-row board");
    let a = place(&b, Piece::I, 1, 0).unwrap();
    assert!(a.game_over, "a vertical I on column 0 would reach row 5");
    assert!(place(&b, Piece::I, 0, 1).is_none(), "a flat I does not fit from column 1");
}

#[test]
fn dellacherie_features_on_a_known_board() {
    // Board after the placement (the placement itself does not matter for these four).
    let b = board(&["....", "#...", "#.##", "##.#"]);
    let a = Afterstate {
        board: b,
        lines: 0,
        landing_row: 1,
        piece_height: 2,
        piece_cells_cleared: 0,
        game_over: false,
    };
    let f = dellacherie_features(&a);
    assert_eq!(f[0], 1.5, "landing height = row 1 + (2 - 1) / 2");
    assert_eq!(f[4], 1.0, "one hole: (2, 0) under (2, 1)");
    // Rows (walls filled): "##.#" 2, "#.##" 2, "#..." 2, "...." 2.
    assert_eq!(f[2], 8.0);
    // Columns from the floor: x0 ###. -> 1; x1 #... -> 1; x2 .#.. -> 3; x3 ##.. -> 1.
    assert_eq!(f[3], 6.0);
    // Wells, open from above: (1, 1) between two filled cells, depth 1 (the covered (2, 0) is a hole).
    assert_eq!(f[5], 1.0);
    let bi = bertsekas_ioffe_features(&a.board);
    assert_eq!(bi.len(), 4 + 3 + 3);
    assert_eq!(&bi[..4], &[3.0, 1.0, 2.0, 2.0]);
}

#[test]
fn tetris_conforms_on_both_boards() {
    for (w, h) in [(10, 20), (10, 10)] {
        let mut game = Tetris::new(w, h).unwrap();
        let report = check_env(&mut game, &[1, 2, 3, 4], 2000);
        assert!(report.ok(), "{w}x{h}: {:?}", report.findings);
        let mut capped = Tetris::new(w, h).unwrap();
        capped.max_placements = Some(5);
        let report = check_env(&mut capped, &[9], 100);
        assert!(report.ok(), "{:?}", report.findings);
    }
    assert!(Tetris::new(20, 20).unwrap_err().to_string().contains("width"));
    let mut fresh = Tetris::standard();
    assert!(matches!(fresh.step(0), Err(Error::NotReset)));
}

#[test]
fn the_same_seed_gives_the_same_game() {
    let mut game = Tetris::new(10, 10).unwrap();
    let a = play(&mut game, &mut Dellacherie, 11).unwrap();
    let b = play(&mut game, &mut Dellacherie, 11).unwrap();
    assert_eq!(a, b);
    let r1 = play(&mut game, &mut RandomPlayer::new(1), 5).unwrap();
    let r2 = play(&mut game, &mut RandomPlayer::new(1), 5).unwrap();
    assert_eq!(r1, r2);
}

#[test]
fn dellacherie_beats_random_by_far_on_the_small_board() {
    let mut game = Tetris::new(10, 10).unwrap();
    let d: u64 = (0..10).map(|s| play(&mut game, &mut Dellacherie, s).unwrap().lines).sum();
    let r: u64 = (0..10).map(|s| play(&mut game, &mut RandomPlayer::new(s), s).unwrap().lines).sum();
    assert!(d > 20 * r.max(1), "Dellacherie {d} lines vs random {r} in 10 games");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Every placement keeps the board's cells: 4 added, `width` removed per cleared line.
    #[test]
    fn placements_conserve_cells(seed in 0u64..10_000, moves in proptest::collection::vec(0usize..40, 1..60)) {
        let mut game = Tetris::new(10, 12).unwrap();
        game.reset(seed);
        for m in moves {
            let legal = game.legal_actions();
            if legal.is_empty() { break; }
            let a = legal[m % legal.len()];
            let before: u32 = game.board().rows.iter().map(|r| r.count_ones()).sum();
            let after = game.afterstate(a).unwrap();
            // The game's cached column heights give the same afterstate as computing them afresh.
            prop_assert_eq!(Some(after.clone()), place(game.board(), game.piece(), a / 10, a % 10));
            let t = game.step(a).unwrap();
            if t.terminated { break; }
            let now: u32 = game.board().rows.iter().map(|r| r.count_ones()).sum();
            prop_assert_eq!(now as i64, before as i64 + 4 - 10 * after.lines as i64);
            prop_assert_eq!(t.reward, after.lines as f64);
        }
    }
}
