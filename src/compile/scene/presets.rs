//! Embedded scenes, addressable by name.

/// An embedded scene: name, one-line description, TOML text.
pub struct Preset {
    /// Name, as given to `hydem run NAME`.
    pub name: &'static str,
    /// One line.
    pub about: &'static str,
    /// The TOML.
    pub toml: &'static str,
}

/// All embedded presets.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "settle-small",
        about: "500 sand grains settling under gravity in a cylinder with a bottom platen (0.05 s)",
        toml: include_str!("../../../scenes/settle-small.toml"),
    },
    Preset {
        name: "dense-100kpa",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 100 kPa",
        toml: include_str!("../../../scenes/dense-100kpa.toml"),
    },
    Preset {
        name: "dense-100kpa-small",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 6 x H 12 mm (about 1,020 grains), 100 kPa",
        toml: include_str!("../../../scenes/dense-100kpa-small.toml"),
    },
    Preset {
        name: "dense-500kpa",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 500 kPa",
        toml: include_str!("../../../scenes/dense-500kpa.toml"),
    },
    Preset {
        name: "dense-500kpa-small",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 6 x H 12 mm (about 1,020 grains), 500 kPa",
        toml: include_str!("../../../scenes/dense-500kpa-small.toml"),
    },
    Preset {
        name: "dense-1mpa",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/dense-1mpa.toml"),
    },
    Preset {
        name: "dense-1mpa-small",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 6 x H 12 mm (about 1,020 grains), 1 MPa",
        toml: include_str!("../../../scenes/dense-1mpa-small.toml"),
    },
    Preset {
        name: "loose-100kpa",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 100 kPa",
        toml: include_str!("../../../scenes/loose-100kpa.toml"),
    },
    Preset {
        name: "loose-100kpa-small",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 6 x H 12 mm (about 800 grains), 100 kPa",
        toml: include_str!("../../../scenes/loose-100kpa-small.toml"),
    },
    Preset {
        name: "loose-500kpa",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 500 kPa",
        toml: include_str!("../../../scenes/loose-500kpa.toml"),
    },
    Preset {
        name: "loose-500kpa-small",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 6 x H 12 mm (about 800 grains), 500 kPa",
        toml: include_str!("../../../scenes/loose-500kpa-small.toml"),
    },
    Preset {
        name: "loose-1mpa",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/loose-1mpa.toml"),
    },
    Preset {
        name: "loose-1mpa-small",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 6 x H 12 mm (about 800 grains), 1 MPa",
        toml: include_str!("../../../scenes/loose-1mpa-small.toml"),
    },
    Preset {
        name: "dense-1mpa-small-xc",
        about:
            "dense-1mpa-small with viscous damping per unit mass and servo every 2 steps: runs in YADE and LIGGGHTS too",
        toml: include_str!("../../../scenes/dense-1mpa-small-xc.toml"),
    },
    Preset {
        name: "dense-1mpa-xc",
        about: "dense-1mpa-small-xc at the size of dense-1mpa-small (D 6 x H 12 mm, about 1,020 grains): \
                the powered cross-code comparison",
        toml: include_str!("../../../scenes/dense-1mpa-xc.toml"),
    },
    Preset {
        name: "loose-1mpa-xc",
        about: "loose-1mpa-small-xc at the size of loose-1mpa-small (D 6 x H 12 mm, about 800 grains): \
                the powered cross-code comparison",
        toml: include_str!("../../../scenes/loose-1mpa-xc.toml"),
    },
    Preset {
        name: "loose-1mpa-small-xc",
        about:
            "loose-1mpa-small with viscous damping per unit mass and servo every 2 steps: runs in YADE and LIGGGHTS too",
        toml: include_str!("../../../scenes/loose-1mpa-small-xc.toml"),
    },
    Preset {
        name: "hydrate-dist-sh00",
        about: "distributed hydrate Sh = 0% in the loose specimen (n = 0.532), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-dist-sh00.toml"),
    },
    Preset {
        name: "hydrate-dist-sh05",
        about: "distributed hydrate Sh = 5% in the loose specimen (n = 0.532), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-dist-sh05.toml"),
    },
    Preset {
        name: "hydrate-dist-sh20",
        about: "distributed hydrate Sh = 20% in the loose specimen (n = 0.532), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-dist-sh20.toml"),
    },
    Preset {
        name: "hydrate-dist-sh50",
        about: "distributed hydrate Sh = 50% in the loose specimen (n = 0.532), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-dist-sh50.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c05",
        about: "patchy hydrate Sh = 20% in 5 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c05.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c10",
        about: "patchy hydrate Sh = 20% in 10 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c10.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c15",
        about: "patchy hydrate Sh = 20% in 15 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c15.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c20",
        about: "patchy hydrate Sh = 20% in 20 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c20.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c25",
        about: "patchy hydrate Sh = 20% in 25 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c25.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh00-c15",
        about: "patchy hydrate Sh = 0% in 15 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh00-c15.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh10-c15",
        about: "patchy hydrate Sh = 10% in 15 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh10-c15.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh30-c15",
        about: "patchy hydrate Sh = 30% in 15 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh30-c15.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh40-c15",
        about: "patchy hydrate Sh = 40% in 15 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh40-c15.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh50-c15",
        about: "patchy hydrate Sh = 50% in 15 clusters, loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh50-c15.toml"),
    },
    Preset {
        name: "dissociation-cs-low",
        about:
            "dissociation of distributed hydrate Sh = 20% under CS from q = 0.5 MPa, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/dissociation-cs-low.toml"),
    },
    Preset {
        name: "dissociation-cs-high",
        about:
            "dissociation of distributed hydrate Sh = 20% under CS from q = 1.3 MPa, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/dissociation-cs-high.toml"),
    },
    Preset {
        name: "dissociation-zs-low",
        about:
            "dissociation of distributed hydrate Sh = 20% under ZS from q = 0.5 MPa, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/dissociation-zs-low.toml"),
    },
    Preset {
        name: "dissociation-zs-high",
        about:
            "dissociation of distributed hydrate Sh = 20% under ZS from q = 1.3 MPa, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/dissociation-zs-high.toml"),
    },
    Preset {
        name: "dissociation-k0-low",
        about:
            "dissociation of distributed hydrate Sh = 20% under K0 from q = 0.5 MPa, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/dissociation-k0-low.toml"),
    },
    Preset {
        name: "dissociation-k0-high",
        about:
            "dissociation of distributed hydrate Sh = 20% under K0 from q = 1.3 MPa, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/dissociation-k0-high.toml"),
    },
    Preset {
        name: "hydrate-dist-sh00-small",
        about: "distributed hydrate Sh = 0% in the loose specimen (n = 0.532), D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-dist-sh00-small.toml"),
    },
    Preset {
        name: "hydrate-dist-sh05-small",
        about: "distributed hydrate Sh = 5% in the loose specimen (n = 0.532), D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-dist-sh05-small.toml"),
    },
    Preset {
        name: "hydrate-dist-sh20-small",
        about: "distributed hydrate Sh = 20% in the loose specimen (n = 0.532), D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-dist-sh20-small.toml"),
    },
    Preset {
        name: "hydrate-dist-sh20-small-xc",
        about: "cross-code distributed hydrate Sh = 20% (cohesive bonds, hydem and YADE), D 3 x H 6 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-dist-sh20-small-xc.toml"),
    },
    Preset {
        name: "dissociation-cs-low-small-xc",
        about: "cross-code dissociation under CS from q = 1.5 MPa of hydrate-dist-sh20-small-xc (hydem and YADE), \
                D 3 x H 6 mm, 1 MPa",
        toml: include_str!("../../../scenes/dissociation-cs-low-small-xc.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-small-xc",
        about: "cross-code patchy hydrate Sh = 20%, 4 clusters (cohesive bonds, hydem and YADE), D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-small-xc.toml"),
    },
    Preset {
        name: "hydrate-patchy-rigid-sh20-small-xc",
        about: "cross-code patchy hydrate Sh = 20%, 4 rigid clusters (hydem and LIGGGHTS), D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-rigid-sh20-small-xc.toml"),
    },
    Preset {
        name: "hydrate-dist-sh50-small",
        about: "distributed hydrate Sh = 50% in the loose specimen (n = 0.532), D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-dist-sh50-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c05-small",
        about: "patchy hydrate Sh = 20% in 5 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c05-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c10-small",
        about: "patchy hydrate Sh = 20% in 10 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c10-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c15-small",
        about: "patchy hydrate Sh = 20% in 15 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c15-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c20-small",
        about: "patchy hydrate Sh = 20% in 20 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c20-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh20-c25-small",
        about: "patchy hydrate Sh = 20% in 25 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh20-c25-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh00-c15-small",
        about: "patchy hydrate Sh = 0% in 15 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh00-c15-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh10-c15-small",
        about: "patchy hydrate Sh = 10% in 15 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh10-c15-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh30-c15-small",
        about: "patchy hydrate Sh = 30% in 15 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh30-c15-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh40-c15-small",
        about: "patchy hydrate Sh = 40% in 15 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh40-c15-small.toml"),
    },
    Preset {
        name: "hydrate-patchy-sh50-c15-small",
        about: "patchy hydrate Sh = 50% in 15 clusters, loose specimen, D 6 x H 12 mm, 1 MPa",
        toml: include_str!("../../../scenes/hydrate-patchy-sh50-c15-small.toml"),
    },
    Preset {
        name: "dissociation-cs-low-small",
        about: "dissociation of distributed hydrate Sh = 20% under CS from q = 0.5 MPa, D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/dissociation-cs-low-small.toml"),
    },
    Preset {
        name: "dissociation-cs-high-small",
        about: "dissociation of distributed hydrate Sh = 20% under CS from q = 1.3 MPa, D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/dissociation-cs-high-small.toml"),
    },
    Preset {
        name: "dissociation-zs-low-small",
        about: "dissociation of distributed hydrate Sh = 20% under ZS from q = 0.5 MPa, D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/dissociation-zs-low-small.toml"),
    },
    Preset {
        name: "dissociation-zs-high-small",
        about: "dissociation of distributed hydrate Sh = 20% under ZS from q = 1.3 MPa, D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/dissociation-zs-high-small.toml"),
    },
    Preset {
        name: "dissociation-k0-low-small",
        about: "dissociation of distributed hydrate Sh = 20% under K0 from q = 0.5 MPa, D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/dissociation-k0-low-small.toml"),
    },
    Preset {
        name: "dissociation-k0-high-small",
        about: "dissociation of distributed hydrate Sh = 20% under K0 from q = 1.3 MPa, D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/dissociation-k0-high-small.toml"),
    },
    Preset {
        name: "paper-dense-100kpa",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `dense-100kpa`: triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 100 kPa",
        toml: include_str!("../../../scenes/paper-dense-100kpa.toml"),
    },
    Preset {
        name: "paper-dense-100kpa-small",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `dense-100kpa-small`: triaxial test, dense (n = 0.402 before consolidation), D 6 x H 12 mm (about 1,020 grains), 100 kPa",
        toml: include_str!("../../../scenes/paper-dense-100kpa-small.toml"),
    },
    Preset {
        name: "paper-dense-500kpa",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `dense-500kpa`: triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 500 kPa",
        toml: include_str!("../../../scenes/paper-dense-500kpa.toml"),
    },
    Preset {
        name: "paper-dense-500kpa-small",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `dense-500kpa-small`: triaxial test, dense (n = 0.402 before consolidation), D 6 x H 12 mm (about 1,020 grains), 500 kPa",
        toml: include_str!("../../../scenes/paper-dense-500kpa-small.toml"),
    },
    Preset {
        name: "paper-dense-1mpa",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `dense-1mpa`: triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/paper-dense-1mpa.toml"),
    },
    Preset {
        name: "paper-dense-1mpa-small",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `dense-1mpa-small`: triaxial test, dense (n = 0.402 before consolidation), D 6 x H 12 mm (about 1,020 grains), 1 MPa",
        toml: include_str!("../../../scenes/paper-dense-1mpa-small.toml"),
    },
    Preset {
        name: "paper-loose-100kpa",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `loose-100kpa`: triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 100 kPa",
        toml: include_str!("../../../scenes/paper-loose-100kpa.toml"),
    },
    Preset {
        name: "paper-loose-100kpa-small",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `loose-100kpa-small`: triaxial test, loose (n = 0.532 before consolidation), D 6 x H 12 mm (about 800 grains), 100 kPa",
        toml: include_str!("../../../scenes/paper-loose-100kpa-small.toml"),
    },
    Preset {
        name: "paper-loose-500kpa",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `loose-500kpa`: triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 500 kPa",
        toml: include_str!("../../../scenes/paper-loose-500kpa.toml"),
    },
    Preset {
        name: "paper-loose-500kpa-small",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `loose-500kpa-small`: triaxial test, loose (n = 0.532 before consolidation), D 6 x H 12 mm (about 800 grains), 500 kPa",
        toml: include_str!("../../../scenes/paper-loose-500kpa-small.toml"),
    },
    Preset {
        name: "paper-loose-1mpa",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `loose-1mpa`: triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/paper-loose-1mpa.toml"),
    },
    Preset {
        name: "paper-loose-1mpa-small",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `loose-1mpa-small`: triaxial test, loose (n = 0.532 before consolidation), D 6 x H 12 mm (about 800 grains), 1 MPa",
        toml: include_str!("../../../scenes/paper-loose-1mpa-small.toml"),
    },
    Preset {
        name: "paper-hydrate-dist-sh20",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `hydrate-dist-sh20`: distributed hydrate Sh = 20% in the loose specimen, D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/paper-hydrate-dist-sh20.toml"),
    },
    Preset {
        name: "paper-hydrate-dist-sh20-small",
        about: "the chosen reading (kn-3e6+no-load, docs/fidelity.md, docs/hydrate.md) of `hydrate-dist-sh20-small`: distributed hydrate Sh = 20% in the loose specimen, D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../../scenes/paper-hydrate-dist-sh20-small.toml"),
    },
    Preset {
        name: "ext-dense-100kpa",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `dense-100kpa`: triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 100 kPa",
        toml: include_str!("../../../scenes/ext-dense-100kpa.toml"),
    },
    Preset {
        name: "ext-dense-100kpa-small",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `dense-100kpa-small`: triaxial test, dense (n = 0.402 before consolidation), D 6 x H 12 mm (about 1,020 grains), 100 kPa",
        toml: include_str!("../../../scenes/ext-dense-100kpa-small.toml"),
    },
    Preset {
        name: "ext-dense-500kpa",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `dense-500kpa`: triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 500 kPa",
        toml: include_str!("../../../scenes/ext-dense-500kpa.toml"),
    },
    Preset {
        name: "ext-dense-500kpa-small",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `dense-500kpa-small`: triaxial test, dense (n = 0.402 before consolidation), D 6 x H 12 mm (about 1,020 grains), 500 kPa",
        toml: include_str!("../../../scenes/ext-dense-500kpa-small.toml"),
    },
    Preset {
        name: "ext-dense-1mpa",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `dense-1mpa`: triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/ext-dense-1mpa.toml"),
    },
    Preset {
        name: "ext-dense-1mpa-small",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `dense-1mpa-small`: triaxial test, dense (n = 0.402 before consolidation), D 6 x H 12 mm (about 1,020 grains), 1 MPa",
        toml: include_str!("../../../scenes/ext-dense-1mpa-small.toml"),
    },
    Preset {
        name: "ext-loose-100kpa",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `loose-100kpa`: triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 100 kPa",
        toml: include_str!("../../../scenes/ext-loose-100kpa.toml"),
    },
    Preset {
        name: "ext-loose-100kpa-small",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `loose-100kpa-small`: triaxial test, loose (n = 0.532 before consolidation), D 6 x H 12 mm (about 800 grains), 100 kPa",
        toml: include_str!("../../../scenes/ext-loose-100kpa-small.toml"),
    },
    Preset {
        name: "ext-loose-500kpa",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `loose-500kpa`: triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 500 kPa",
        toml: include_str!("../../../scenes/ext-loose-500kpa.toml"),
    },
    Preset {
        name: "ext-loose-500kpa-small",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `loose-500kpa-small`: triaxial test, loose (n = 0.532 before consolidation), D 6 x H 12 mm (about 800 grains), 500 kPa",
        toml: include_str!("../../../scenes/ext-loose-500kpa-small.toml"),
    },
    Preset {
        name: "ext-loose-1mpa",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `loose-1mpa`: triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../../scenes/ext-loose-1mpa.toml"),
    },
    Preset {
        name: "ext-loose-1mpa-small",
        about: "the extended model (kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2: rolling resistance, docs/fidelity.md, Fidelity II) of `loose-1mpa-small`: triaxial test, loose (n = 0.532 before consolidation), D 6 x H 12 mm (about 800 grains), 1 MPa",
        toml: include_str!("../../../scenes/ext-loose-1mpa-small.toml"),
    },
];

/// The reading of the paper the `paper-` presets are (docs/fidelity.md): each is its
/// literal preset (the name without `paper-`) under this reading, as
/// `hydem paper --reading` runs it.
pub const PAPER_READING: &str = "kn-3e6+no-load";

/// The reading the `ext-` presets are (docs/fidelity.md, Fidelity II): the extended
/// model (linear contacts with rolling resistance) that the study found closest to the
/// paper's hydrate-free numbers; each is its literal preset under this reading.
pub const EXT_READING: &str = "kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2";

/// The scene `hydem run` uses without an argument.
pub const DEFAULT: &str = "dense-1mpa-small";

/// Find a preset by name.
pub fn find(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses_and_compiles() {
        assert!(find(DEFAULT).is_some());
        for p in PRESETS {
            let s = crate::compile::scene::parse(p.toml, p.name).unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert_eq!(s.name.as_deref(), Some(p.name), "preset name inside the TOML");
            let built = match &s.triaxial {
                Some(t) => crate::study::protocol::build(&s, t).map(|b| b.0),
                None => crate::compile::build::build_engine(&s, std::path::Path::new(".")),
            };
            let e = built.unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert!(!e.world().particles.is_empty());
        }
    }
}
