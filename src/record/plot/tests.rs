use super::*;

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

#[test]
fn nice_steps_are_1_2_5() {
    for (span, step) in [
        (1.0, 0.2),
        (10.0, 2.0),
        (0.3, 0.05),
        (7.0, 1.0),
        (250.0, 50.0),
        (1e-6, 2e-7),
    ] {
        let s = nice_step(span);
        assert!((s / step - 1.0).abs() < 1e-12, "span {span}: {s}");
    }
    assert_eq!(nice_step(0.0), 1.0);
    assert_eq!(nice_step(f64::NAN), 1.0);
    assert_eq!(nice_step(f64::INFINITY), 1.0);
}

#[test]
fn axis_covers_data_with_ticks() {
    let a = Axis::new(None, Some((0.13, 1.87)));
    assert!(a.lo <= 0.13 && a.hi >= 1.87);
    assert_eq!(a.lo, 0.0);
    assert!((a.hi - 2.0).abs() < 1e-12);
    let labels: Vec<&str> = a.ticks.iter().map(|(_, s)| s.as_str()).collect();
    assert_eq!(
        labels,
        ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0", "1.2", "1.4", "1.6", "1.8", "2.0"]
    );
    let a = Axis::new(None, Some((-3.0, 17.0)));
    let labels: Vec<&str> = a.ticks.iter().map(|(_, s)| s.as_str()).collect();
    assert_eq!(labels, ["-5", "0", "5", "10", "15", "20"]);
    // Negative zero never shows.
    let a = Axis::new(None, Some((-0.4, 0.4)));
    assert!(a.ticks.iter().all(|(_, s)| s != "-0.0"), "{:?}", a.ticks);
    // Large magnitudes in scientific notation.
    let a = Axis::new(None, Some((1.0e6, 5.0e6)));
    assert!(a.ticks.iter().any(|(_, s)| s == "2e6" || s == "2.0e6"), "{:?}", a.ticks);
}

#[test]
fn degenerate_and_invalid_ranges() {
    for data in [
        Some((5.0, 5.0)),
        Some((0.0, 0.0)),
        None,
        Some((f64::NAN, 1.0)),
        Some((2.0, 1.0)),
    ] {
        let a = Axis::new(None, data);
        assert!(a.lo < a.hi && a.lo.is_finite() && a.hi.is_finite(), "{data:?}: {a:?}");
        assert!(!a.ticks.is_empty());
    }
    let a = Axis::new(None, Some((-1e308, 1e308)));
    assert!(a.lo < a.hi && (a.hi - a.lo).is_finite());
    let a = Axis::new(Some((1.0, 1.0)), Some((0.0, 3.0)));
    assert_eq!((a.lo, a.hi), (0.0, 3.0));
    let a = Axis::new(Some((0.0, 0.5)), Some((0.0, 3.0)));
    assert_eq!((a.lo, a.hi), (0.0, 0.5));
    let a = Axis::new(None, Some((1.0, 1.0 + 1e-14)));
    assert!(a.lo < 1.0 && a.hi > 1.0);
    // A fixed range of one ulp at a large magnitude falls back to the data.
    let a = Axis::new(Some((1.0e20, 1.0e20 + 16384.0)), Some((0.0, 3.0)));
    assert_eq!((a.lo, a.hi), (0.0, 3.0));
    assert!(ticks(1.0e20, 1.0e20 + 16384.0, 4096.0).len() <= 101);
    assert!(ticks(0.0, 1.0, 0.1).len() == 11);
}

#[test]
fn svg_has_labels_series_and_escapes() {
    let c = Chart::new("A <b> & \"c\"", "x (m)", "y (Pa)")
        .with(Series::line(
            "first",
            vec![(0.0, 1.0), (1.0, 2.0), (f64::NAN, 3.0), (2.0, 2.5), (3.0, 3.5)],
        ))
        .with(Series::markers("points", vec![(0.5, 1.5), (f64::INFINITY, 0.0)]))
        .with(Series::dashed("fit", vec![(0.0, 1.0), (3.0, 4.0)]));
    let s = c.to_svg(640, 480);
    let doc = usvg::roxmltree::Document::parse(&s).expect("well-formed XML");
    assert_eq!(doc.root_element().attribute("width"), Some("640"));
    assert!(s.contains("A &lt;b&gt; &amp; &quot;c&quot;"));
    for t in ["x (m)", "y (Pa)", "first", "points", "fit"] {
        assert!(s.contains(&format!(">{t}<")), "{t}");
    }
    // The NaN breaks the line in two; the infinite marker is skipped.
    let polylines = doc.descendants().filter(|n| n.has_tag_name("polyline")).count();
    assert_eq!(polylines, 3);
    let marker_circles = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("series-1"))
        .flat_map(|g| g.children().filter(|n| n.has_tag_name("circle")))
        .count();
    assert_eq!(marker_circles, 1);
    assert!(s.contains("stroke-dasharray"));
    assert!(!s.contains("NaN") && !s.contains("inf"));
}

#[test]
fn empty_chart_renders_with_a_note() {
    let c = Chart::new("empty", "x", "y");
    let s = c.to_svg(0, u32::MAX);
    assert!(s.contains(">no data<"));
    assert!(s.contains(&format!("width=\"{MIN_SIZE}\"")) && s.contains(&format!("height=\"{MAX_SIZE}\"")));
    usvg::roxmltree::Document::parse(&s).unwrap();
    let c = Chart::new("", "", "").with(Series::line("all NaN", vec![(f64::NAN, f64::NAN)]));
    let s = c.to_svg(300, 200);
    assert!(s.contains(">no data<") && s.contains("all NaN (no data)"));
    usvg::roxmltree::Document::parse(&s).unwrap();
}

#[test]
fn legend_avoids_the_data() {
    // Data in the top right corner: the legend goes elsewhere.
    let pts: Vec<(f64, f64)> = (0..50)
        .map(|i| (9.0 + i as f64 / 50.0, 9.0 + i as f64 / 50.0))
        .collect();
    let c = Chart::new("t", "x", "y")
        .with(Series::markers("cluster", pts))
        .with(Series::markers("corner", vec![(0.0, 0.0)]));
    let s = c.to_svg(600, 400);
    let doc = usvg::roxmltree::Document::parse(&s).unwrap();
    let legend = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("legend"))
        .unwrap();
    let rect = legend.children().find(|n| n.has_tag_name("rect")).unwrap();
    let x: f64 = rect.attribute("x").unwrap().parse().unwrap();
    let y: f64 = rect.attribute("y").unwrap().parse().unwrap();
    // Not the top-right corner.
    assert!(x < 300.0 || y > 200.0, "legend at {x}, {y}");
}

#[test]
fn png_has_the_svg_size() {
    let dir = crate::testdir::tempdir().unwrap();
    let c = Chart::new("sine", "x (rad)", "sin x (-)").with(Series::line(
        "sin",
        (0..100).map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin())).collect(),
    ));
    let files = c.save_sized(&dir.path().join("sine.v1"), 333, 222).unwrap();
    assert_eq!(files[0], dir.path().join("sine.v1.svg"));
    let png = std::fs::read(&files[1]).unwrap();
    assert_eq!(png_size(&png), (333, 222));
    let pm = tiny_skia::Pixmap::decode_png(&png).unwrap();
    assert_eq!((pm.width(), pm.height()), (333, 222));
    // Something other than white was drawn (the frame, the line).
    assert!(pm.pixels().iter().any(|p| p.red() < 128));
    // An invalid SVG is an error naming the file, not a panic.
    let err = to_png("<svg", &dir.path().join("bad.png")).unwrap_err();
    assert!(err.to_string().contains("bad.png"), "{err}");
}

#[test]
fn text_is_drawn_when_a_font_exists() {
    let dir = crate::testdir::tempdir().unwrap();
    let path = dir.path().join("text.png");
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="60"><text x="10" y="40" font-size="30" font-family="sans-serif">Hello</text></svg>"#;
    to_png(svg, &path).unwrap();
    let pm = tiny_skia::Pixmap::decode_png(&std::fs::read(&path).unwrap()).unwrap();
    let dark = pm.pixels().iter().filter(|p| p.red() < 128).count();
    // Without any font the PNG renders blank (documented); with one, text shows.
    assert_eq!(
        dark > 50,
        font_family().is_some(),
        "{dark} dark pixels, font {:?}",
        font_family()
    );
}

#[test]
fn tick_labels() {
    assert_eq!(tick_label(0.30000000000000004, 0.1, 1.0), "0.3");
    assert_eq!(tick_label(-1e-17, 0.1, 1.0), "0.0");
    assert_eq!(tick_label(2.5e-4, 5e-5, 3e-4), "2.5e-4");
    assert_eq!(tick_label(3.0e7, 1.0e7, 5.0e7), "3e7");
    assert_eq!(tick_label(120.0, 20.0, 200.0), "120");
}
