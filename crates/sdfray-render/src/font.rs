//! A tiny built-in 5×7 bitmap font, for labels on heatmaps, colour bars and
//! mosaics, so that no font file or font crate is needed.
//!
//! The glyphs are capitals, digits and a little punctuation, drawn for this
//! project. Lower-case letters are drawn as capitals; any other character is
//! drawn as `?`. Each glyph is 5 pixels wide and 7 tall, and text advances 6
//! pixels per character (one column of spacing), times the scale.

/// Glyph width in pixels (before scaling).
pub const GLYPH_WIDTH: u32 = 5;
/// Glyph height in pixels (before scaling).
pub const GLYPH_HEIGHT: u32 = 7;
/// Horizontal advance per character in pixels (before scaling).
pub const ADVANCE: u32 = GLYPH_WIDTH + 1;

/// Parses a glyph drawn as 7 rows of 5 characters (`#` set, `.` clear) into
/// one bit mask per row, bit 4 being the leftmost column.
const fn glyph(art: &str) -> [u8; 7] {
    let bytes = art.as_bytes();
    let mut rows = [0u8; 7];
    let mut row = 0;
    let mut col = 0;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'#' => {
                rows[row] |= 1 << (4 - col);
                col += 1;
            }
            b'.' => col += 1,
            _ => {}
        }
        if col == 5 {
            col = 0;
            row += 1;
        }
        i += 1;
    }
    assert!(row == 7, "a glyph has 7 rows of 5 pixels");
    rows
}

/// The characters the font draws, with their glyphs.
const GLYPHS: &[(char, [u8; 7])] = &[
    ('A', glyph(".###. #...# #...# ##### #...# #...# #...#")),
    ('B', glyph("####. #...# #...# ####. #...# #...# ####.")),
    ('C', glyph(".###. #...# #.... #.... #.... #...# .###.")),
    ('D', glyph("####. #...# #...# #...# #...# #...# ####.")),
    ('E', glyph("##### #.... #.... ####. #.... #.... #####")),
    ('F', glyph("##### #.... #.... ####. #.... #.... #....")),
    ('G', glyph(".###. #...# #.... #.### #...# #...# .####")),
    ('H', glyph("#...# #...# #...# ##### #...# #...# #...#")),
    ('I', glyph(".###. ..#.. ..#.. ..#.. ..#.. ..#.. .###.")),
    ('J', glyph("..### ...#. ...#. ...#. ...#. #..#. .##..")),
    ('K', glyph("#...# #..#. #.#.. ##... #.#.. #..#. #...#")),
    ('L', glyph("#.... #.... #.... #.... #.... #.... #####")),
    ('M', glyph("#...# ##.## #.#.# #.#.# #...# #...# #...#")),
    ('N', glyph("#...# #...# ##..# #.#.# #..## #...# #...#")),
    ('O', glyph(".###. #...# #...# #...# #...# #...# .###.")),
    ('P', glyph("####. #...# #...# ####. #.... #.... #....")),
    ('Q', glyph(".###. #...# #...# #...# #.#.# #..#. .##.#")),
    ('R', glyph("####. #...# #...# ####. #.#.. #..#. #...#")),
    ('S', glyph(".#### #.... #.... .###. ....# ....# ####.")),
    ('T', glyph("##### ..#.. ..#.. ..#.. ..#.. ..#.. ..#..")),
    ('U', glyph("#...# #...# #...# #...# #...# #...# .###.")),
    ('V', glyph("#...# #...# #...# #...# #...# .#.#. ..#..")),
    ('W', glyph("#...# #...# #...# #.#.# #.#.# #.#.# .#.#.")),
    ('X', glyph("#...# #...# .#.#. ..#.. .#.#. #...# #...#")),
    ('Y', glyph("#...# #...# .#.#. ..#.. ..#.. ..#.. ..#..")),
    ('Z', glyph("##### ....# ...#. ..#.. .#... #.... #####")),
    ('0', glyph(".###. #...# #..## #.#.# ##..# #...# .###.")),
    ('1', glyph("..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###.")),
    ('2', glyph(".###. #...# ....# ...#. ..#.. .#... #####")),
    ('3', glyph("##### ...#. ..#.. ...#. ....# #...# .###.")),
    ('4', glyph("...#. ..##. .#.#. #..#. ##### ...#. ...#.")),
    ('5', glyph("##### #.... ####. ....# ....# #...# .###.")),
    ('6', glyph("..##. .#... #.... ####. #...# #...# .###.")),
    ('7', glyph("##### ....# ...#. ..#.. .#... .#... .#...")),
    ('8', glyph(".###. #...# #...# .###. #...# #...# .###.")),
    ('9', glyph(".###. #...# #...# .#### ....# ...#. .##..")),
    (' ', glyph("..... ..... ..... ..... ..... ..... .....")),
    ('-', glyph("..... ..... ..... .###. ..... ..... .....")),
    ('+', glyph("..... ..#.. ..#.. ##### ..#.. ..#.. .....")),
    ('=', glyph("..... ..... ##### ..... ##### ..... .....")),
    ('.', glyph("..... ..... ..... ..... ..... .##.. .##..")),
    (',', glyph("..... ..... ..... ..... .##.. ..#.. .#...")),
    (':', glyph("..... .##.. .##.. ..... .##.. .##.. .....")),
    ('(', glyph("...#. ..#.. .#... .#... .#... ..#.. ...#.")),
    (')', glyph(".#... ..#.. ...#. ...#. ...#. ..#.. .#...")),
    ('[', glyph(".###. .#... .#... .#... .#... .#... .###.")),
    (']', glyph(".###. ...#. ...#. ...#. ...#. ...#. .###.")),
    ('/', glyph("..... ....# ...#. ..#.. .#... #.... .....")),
    ('%', glyph("##... ##..# ...#. ..#.. .#... #..## ...##")),
    ('_', glyph("..... ..... ..... ..... ..... ..... #####")),
    ('\'', glyph("..#.. ..#.. .#... ..... ..... ..... .....")),
    ('?', glyph(".###. #...# ....# ...#. ..#.. ..... ..#..")),
];

/// The glyph of `c`: its 7 row masks (bit 4 is the leftmost column).
#[must_use]
pub fn glyph_of(c: char) -> [u8; 7] {
    let c = c.to_ascii_uppercase();
    GLYPHS
        .iter()
        .find(|(g, _)| *g == c)
        .or_else(|| GLYPHS.iter().find(|(g, _)| *g == '?'))
        .map(|(_, rows)| *rows)
        .unwrap_or([0; 7])
}

/// Whether the font has a glyph of its own for `c` (case-insensitive).
#[must_use]
pub fn has_glyph(c: char) -> bool {
    let c = c.to_ascii_uppercase();
    GLYPHS.iter().any(|(g, _)| *g == c)
}

/// Width in pixels of `text` drawn at `scale` (no trailing spacing).
#[must_use]
pub fn text_width(text: &str, scale: u32) -> u32 {
    let n = text.chars().count() as u32;
    if n == 0 {
        0
    } else {
        (n * ADVANCE - 1) * scale
    }
}

/// Height in pixels of a line of text at `scale`.
#[must_use]
pub fn text_height(scale: u32) -> u32 {
    GLYPH_HEIGHT * scale
}

/// Calls `set(x, y)` for every pixel of `text` drawn with its top-left corner
/// at the origin, each font pixel becoming a `scale × scale` block.
pub fn rasterize(text: &str, scale: u32, mut set: impl FnMut(u32, u32)) {
    for (i, c) in text.chars().enumerate() {
        let x0 = i as u32 * ADVANCE * scale;
        for (row, bits) in glyph_of(c).iter().enumerate() {
            for col in 0..GLYPH_WIDTH {
                if bits & (1 << (4 - col)) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            set(x0 + col * scale + dx, row as u32 * scale + dy);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digits_letters_and_punctuation_have_glyphs() {
        for c in "0123456789abcdefghijklmnopqrstuvwxyz -+=.,:()[]/%_'?".chars() {
            assert!(has_glyph(c), "no glyph for {c:?}");
        }
        // Every glyph but the space sets some pixel.
        for (c, rows) in GLYPHS {
            assert!(*c == ' ' || rows.iter().any(|&r| r != 0), "{c:?} is blank");
        }
    }

    #[test]
    fn glyphs_are_distinct() {
        for (i, (a, ga)) in GLYPHS.iter().enumerate() {
            for (b, gb) in &GLYPHS[i + 1..] {
                assert_ne!(ga, gb, "{a:?} and {b:?} look the same");
            }
        }
    }

    #[test]
    fn unknown_characters_draw_as_question_marks() {
        assert_eq!(glyph_of('§'), glyph_of('?'));
        assert_eq!(glyph_of('a'), glyph_of('A'));
    }

    #[test]
    fn text_width_counts_spacing_between_characters() {
        assert_eq!(text_width("", 2), 0);
        assert_eq!(text_width("1", 1), 5);
        assert_eq!(text_width("12", 1), 11);
        assert_eq!(text_width("12", 3), 33);
        let mut max_x = 0;
        rasterize("W8", 2, |x, _| max_x = max_x.max(x));
        assert_eq!(max_x + 1, text_width("W8", 2));
    }
}
