//! The laid-out [`Figure`] drawn: as SVG text written by hand, or rasterized to PNG with
//! `plotters`' bitmap backend and DejaVu Sans from the binary (no system fonts).

use std::fmt::Write as _;
use std::sync::OnceLock;

use plotters::element::DashedPathElement;
use plotters::prelude::{BitMapBackend, Circle, IntoDrawingArea, PathElement, Rectangle, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontFamily, FontStyle, IntoFont, RGBColor, ShapeStyle, TextStyle};

use super::*;

impl Figure {
    /// The whole figure as one SVG document: frame, grid and ticks, the series, the legend.
    /// Long (about 90 lines) because it is one document written top to bottom; each part is a
    /// few `writeln!`s that read in the order they draw.
    pub(super) fn to_svg(&self) -> String {
        let mut svg = String::new();
        // `fmt::Write` for `String` cannot fail, hence the ignored results.
        let _ = writeln!(
            svg,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
             viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans, Verdana, sans-serif\" \
             font-size=\"{FONT_SIZE}\">",
            w = self.width,
            h = self.height
        );
        let _ = writeln!(svg, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
        for shape in &self.shapes {
            match shape {
                Shape::Line {
                    points,
                    color,
                    width,
                    dashed,
                } => {
                    let mut d = String::new();
                    for (i, (x, y)) in points.iter().enumerate() {
                        let _ = write!(d, "{}{x:.2},{y:.2}", if i == 0 { "M" } else { " L" });
                    }
                    let dash = if *dashed {
                        format!(" stroke-dasharray=\"{} {}\"", DASH.0, DASH.1)
                    } else {
                        String::new()
                    };
                    let _ = writeln!(
                        svg,
                        "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\" \
                         stroke-linejoin=\"round\"{dash}/>",
                        hex(*color)
                    );
                }
                Shape::Dot {
                    center,
                    radius,
                    color,
                } => {
                    let _ = writeln!(
                        svg,
                        "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{radius}\" fill=\"{}\"/>",
                        center.0,
                        center.1,
                        hex(*color)
                    );
                }
                Shape::Rect {
                    min,
                    max,
                    stroke,
                    fill,
                } => {
                    let _ = writeln!(
                        svg,
                        "<rect x=\"{:.2}\" y=\"{:.2}\" width=\"{:.2}\" height=\"{:.2}\" \
                         fill=\"{}\" stroke=\"{}\"/>",
                        min.0,
                        min.1,
                        max.0 - min.0,
                        max.1 - min.1,
                        fill.map_or_else(|| "none".to_string(), hex),
                        hex(*stroke)
                    );
                }
                Shape::Text {
                    at,
                    text,
                    anchor,
                    color,
                } => {
                    let anchor = match anchor {
                        Anchor::Start => "start",
                        Anchor::Middle => "middle",
                        Anchor::End => "end",
                    };
                    let _ = writeln!(
                        svg,
                        "<text x=\"{:.2}\" y=\"{:.2}\" dy=\"0.35em\" text-anchor=\"{anchor}\" \
                         fill=\"{}\">{}</text>",
                        at.0,
                        at.1,
                        hex(*color),
                        xml_escape(text)
                    );
                }
            }
        }
        svg.push_str("</svg>\n");
        svg
    }

    /// The figure as `width * height` RGB bytes, row 0 at the top; `Err` is plotters' message.
    pub(super) fn rasterize(&self) -> Result<Vec<u8>, String> {
        let font = plot_font()?;
        let mut rgb = vec![255u8; self.width as usize * self.height as usize * 3];
        {
            let root =
                BitMapBackend::with_buffer(&mut rgb, (self.width, self.height)).into_drawing_area();
            let px = |(x, y): (f64, f64)| (x.round() as i32, y.round() as i32);
            let err = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
            for shape in &self.shapes {
                match shape {
                    Shape::Line {
                        points,
                        color,
                        width,
                        dashed,
                    } => {
                        let style = ShapeStyle::from(&rgb_color(*color))
                            .stroke_width(width.round().max(1.0) as u32);
                        let points: Vec<(i32, i32)> = points.iter().copied().map(px).collect();
                        if *dashed {
                            root.draw(&DashedPathElement::new(
                                points,
                                DASH.0 as i32,
                                DASH.1 as i32,
                                style,
                            ))
                            .map_err(err)?;
                        } else {
                            root.draw(&PathElement::new(points, style)).map_err(err)?;
                        }
                    }
                    Shape::Dot {
                        center,
                        radius,
                        color,
                    } => {
                        let style = ShapeStyle::from(&rgb_color(*color)).filled();
                        root.draw(&Circle::new(px(*center), radius.round() as i32, style))
                            .map_err(err)?;
                    }
                    Shape::Rect {
                        min,
                        max,
                        stroke,
                        fill,
                    } => {
                        if let Some(fill) = fill {
                            let style = ShapeStyle::from(&rgb_color(*fill)).filled();
                            root.draw(&Rectangle::new([px(*min), px(*max)], style))
                                .map_err(err)?;
                        }
                        let style = ShapeStyle::from(&rgb_color(*stroke));
                        root.draw(&Rectangle::new([px(*min), px(*max)], style))
                            .map_err(err)?;
                    }
                    Shape::Text {
                        at,
                        text,
                        anchor,
                        color,
                    } => {
                        let h_pos = match anchor {
                            Anchor::Start => HPos::Left,
                            Anchor::Middle => HPos::Center,
                            Anchor::End => HPos::Right,
                        };
                        let color = rgb_color(*color);
                        let style = TextStyle::from((font, FONT_SIZE).into_font())
                            .color(&color)
                            .pos(Pos::new(h_pos, VPos::Center));
                        root.draw(&Text::new(text.as_str(), px(*at), style))
                            .map_err(err)?;
                    }
                }
            }
            root.present().map_err(err)?;
        }
        Ok(rgb)
    }
}

/// The family name under which DejaVu Sans is registered with plotters (once per process).
fn plot_font() -> Result<FontFamily<'static>, String> {
    const NAME: &str = "sppm-dejavu-sans";
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let registered = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(NAME, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if registered {
        Ok(FontFamily::Name(NAME))
    } else {
        Err("the embedded DejaVu Sans font could not be loaded".to_string())
    }
}

fn rgb_color(color: Rgb) -> RGBColor {
    RGBColor(color.0, color.1, color.2)
}

fn hex(color: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", color.0, color.1, color.2)
}

fn xml_escape(text: &str) -> String {
    let mut escaped = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => escaped.push_str("&amp;"),
            '<' => escaped.push_str("&lt;"),
            '>' => escaped.push_str("&gt;"),
            '"' => escaped.push_str("&quot;"),
            '\'' => escaped.push_str("&apos;"),
            c => escaped.push(c),
        }
    }
    escaped
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_for_xml() {
        assert_eq!(xml_escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
