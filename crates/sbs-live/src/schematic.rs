//! The control circuits as drawings: every element of a netlist broken into its
//! two-terminal parts (a supply, a fuse, each contact of a switch or contactor, a
//! contactor's coil, a diode, a photo sensor's contact, a solenoid, motor or lamp),
//! each drawn as a symbol on a wire between the places of its two nodes.
//!
//! The places are hand-laid for the paper's circuits: one ladder for the main
//! circuits of Figs 5, 6 and 7 and the project's variants (they share their node
//! names: the supply rail `p` on top, ground `0` below, the left section left, the
//! right one mirrored, P3's node `m` in the middle), and one for Fig 8. A netlist whose
//! nodes are not all placed by a hand layout (a user's netlist) gets a generic grid:
//! nodes in rows by their distance from the supply in parts, ground a bus below.
//! The page draws the symbols and lights them from the state frame's `elements`.

use sbs_circuit::netlist::{ContactKind, ElementKind, LoadKind, Netlist, NodeId, SupplyKind};
use serde_json::{json, Value};

/// Where a node is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Place {
    /// A point.
    Point(f64, f64),
    /// A horizontal bus at `y` from `x0` to `x1` (a rail): a part attaches where it
    /// stands.
    Bus { y: f64, x0: f64, x1: f64 },
}

/// A hand-laid drawing: its size, the nodes' places and some parts' routes.
struct Layout {
    name: &'static str,
    width: f64,
    height: f64,
    nodes: &'static [(&'static str, Place)],
    /// (part key, from node, to node, intermediate points, where along the longest
    /// segment the symbol sits 0…1): the route of a part with these ends.
    routes: &'static [Route],
}

type Route = (
    &'static str,
    &'static str,
    &'static str,
    &'static [(f64, f64)],
    f64,
);

const P: Place = Place::Bus {
    y: 40.0,
    x0: 60.0,
    x1: 540.0,
};

/// Figs 5–7 and the variants: the left section at x < 300, the right one mirrored.
const FIG5: Layout = Layout {
    name: "fig5-family",
    width: 600.0,
    height: 300.0,
    nodes: &[
        (
            "0",
            Place::Bus {
                y: 280.0,
                x0: 20.0,
                x1: 580.0,
            },
        ),
        ("v", Place::Point(20.0, 40.0)),
        ("p", P),
        ("s1", Place::Point(130.0, 100.0)),
        ("a1", Place::Point(80.0, 190.0)),
        ("ja", Place::Point(180.0, 100.0)),
        ("sa", Place::Point(180.0, 220.0)),
        ("x1", Place::Point(240.0, 190.0)),
        ("k1", Place::Point(80.0, 235.0)),
        ("m", Place::Point(300.0, 140.0)),
        ("m2", Place::Point(330.0, 140.0)),
        ("s2", Place::Point(470.0, 100.0)),
        ("a2", Place::Point(520.0, 190.0)),
        ("jb", Place::Point(420.0, 100.0)),
        ("sb", Place::Point(420.0, 220.0)),
        ("x2", Place::Point(360.0, 190.0)),
        ("k2", Place::Point(520.0, 235.0)),
    ],
    routes: &[
        ("b1.1-2", "x1", "jb", &[(240.0, 72.0), (420.0, 72.0)], 0.78),
        ("b2.1-2", "x2", "ja", &[(360.0, 58.0), (180.0, 58.0)], 0.78),
        ("C1.13-14", "m", "a1", &[(100.0, 140.0), (100.0, 190.0)], 0.5),
        ("C2.13-14", "m", "a2", &[(500.0, 140.0), (500.0, 190.0)], 0.5),
        (
            "C2.13-14",
            "m2",
            "a2",
            &[(330.0, 176.0), (500.0, 176.0), (500.0, 190.0)],
            0.35,
        ),
        ("C1.L2-T2", "a1", "x1", &[], 0.3),
        ("C2.L2-T2", "a2", "x2", &[], 0.3),
        // Fig 5 without diodes and Fig 6: the start contact feeds a1 itself
        ("C1.L1-T1", "a1", "ja", &[(130.0, 190.0), (130.0, 100.0)], 0.5),
        ("C2.L1-T1", "a2", "jb", &[(470.0, 190.0), (470.0, 100.0)], 0.5),
    ],
};

/// Fig 8: the auxiliary circuit.
const FIG8: Layout = Layout {
    name: "fig8",
    width: 600.0,
    height: 220.0,
    nodes: &[
        (
            "0",
            Place::Bus {
                y: 200.0,
                x0: 20.0,
                x1: 580.0,
            },
        ),
        ("v", Place::Point(20.0, 40.0)),
        ("p", P),
        ("l", Place::Point(150.0, 100.0)),
        ("r", Place::Point(450.0, 100.0)),
        ("mv", Place::Point(300.0, 130.0)),
    ],
    routes: &[
        ("V1", "mv", "0", &[(240.0, 130.0), (240.0, 200.0)], 0.5),
        ("M", "mv", "0", &[(360.0, 130.0), (360.0, 200.0)], 0.5),
    ],
};

const LAYOUTS: [&Layout; 2] = [&FIG5, &FIG8];

/// One two-terminal part of an element.
struct Part {
    /// The element's name.
    element: String,
    /// The contact's label, for a contact.
    contact: Option<String>,
    /// `supply`, `supply-ac`, `fuse`, `wire`, `contact-no`, `contact-nc`, `coil`,
    /// `diode`, `sensor`, `solenoid`, `motor`, `lamp`.
    symbol: &'static str,
    from: NodeId,
    to: NodeId,
}

impl Part {
    fn key(&self) -> String {
        match &self.contact {
            Some(c) => format!("{}.{c}", self.element),
            None => self.element.clone(),
        }
    }
}

fn parts(n: &Netlist) -> Vec<Part> {
    let mut out = vec![];
    let contact_symbol = |k: ContactKind| match k {
        ContactKind::NormallyOpen => "contact-no",
        ContactKind::NormallyClosed => "contact-nc",
    };
    for e in &n.elements {
        let mut push = |contact: Option<String>, symbol, from, to| {
            out.push(Part {
                element: e.name.clone(),
                contact,
                symbol,
                from,
                to,
            })
        };
        match &e.kind {
            ElementKind::Supply(s) => {
                let sym = match s.kind {
                    SupplyKind::Dc => "supply",
                    SupplyKind::Ac { .. } => "supply-ac",
                };
                push(None, sym, s.plus, s.minus)
            }
            ElementKind::Fuse(f) => push(None, "fuse", f.from, f.to),
            ElementKind::Wire(w) => push(None, "wire", w.from, w.to),
            ElementKind::Button(b) => {
                for c in &b.contacts {
                    let k = &c.contact;
                    push(Some(k.label.clone()), contact_symbol(k.kind), k.from, k.to)
                }
            }
            ElementKind::Diode(d) => push(None, "diode", d.anode, d.cathode),
            ElementKind::Contactor(c) => {
                push(None, "coil", c.a1, c.a2);
                for k in &c.contacts {
                    push(Some(k.label.clone()), contact_symbol(k.kind), k.from, k.to)
                }
            }
            ElementKind::Sensor(s) => {
                let label = (!s.label.is_empty()).then(|| s.label.clone());
                push(label, "sensor", s.from, s.to)
            }
            ElementKind::Load(l) => {
                let sym = match l.kind {
                    LoadKind::Solenoid => "solenoid",
                    LoadKind::Motor => "motor",
                    LoadKind::Lamp => "lamp",
                };
                push(None, sym, l.from, l.to)
            }
        }
    }
    out
}

/// The first hand layout that places every node of `n`.
fn hand_layout(n: &Netlist) -> Option<&'static Layout> {
    LAYOUTS
        .into_iter()
        .find(|l| n.nodes.iter().all(|name| l.nodes.iter().any(|(k, _)| k == name)))
}

/// The generic grid: ground a bus at the bottom; the other nodes in rows by their
/// distance in parts from a supply's plus terminal (breadth first, ground not
/// crossed), in netlist order within a row.
fn grid(n: &Netlist, parts: &[Part]) -> (f64, f64, Vec<Place>) {
    let count = n.nodes.len();
    let mut depth = vec![usize::MAX; count];
    let mut queue = std::collections::VecDeque::new();
    for e in &n.elements {
        if let ElementKind::Supply(s) = &e.kind {
            if s.plus.0 != 0 && depth[s.plus.0] == usize::MAX {
                depth[s.plus.0] = 0;
                queue.push_back(s.plus.0);
            }
        }
    }
    while let Some(i) = queue.pop_front() {
        for p in parts {
            for (a, b) in [(p.from.0, p.to.0), (p.to.0, p.from.0)] {
                if a == i && b != 0 && depth[b] == usize::MAX {
                    depth[b] = depth[i] + 1;
                    queue.push_back(b);
                }
            }
        }
    }
    // nodes reached by nothing (a floating net) go to a last row
    let last = depth
        .iter()
        .filter(|d| **d != usize::MAX)
        .max()
        .copied()
        .unwrap_or(0)
        + 1;
    for d in depth.iter_mut().skip(1) {
        if *d == usize::MAX {
            *d = last;
        }
    }
    let rows = depth.iter().skip(1).max().copied().unwrap_or(0) + 1;
    let mut in_row = vec![0usize; rows];
    let widest = (1..count).fold(vec![0usize; rows], |mut w, i| {
        w[depth[i]] += 1;
        w
    });
    let cols = widest.iter().max().copied().unwrap_or(1).max(1);
    let width = (120.0 * cols as f64 + 80.0).max(600.0);
    let height = 80.0 * rows as f64 + 100.0;
    let mut places = vec![
        Place::Bus {
            y: height - 20.0,
            x0: 20.0,
            x1: width - 20.0,
        };
        count
    ];
    for i in 1..count {
        let r = depth[i];
        let k = in_row[r];
        in_row[r] += 1;
        let span = width / (widest[r] as f64 + 1.0);
        places[i] = Place::Point(span * (k as f64 + 1.0), 40.0 + 80.0 * r as f64);
    }
    (width, height, places)
}

fn attach(at: Place, other: Place) -> (f64, f64) {
    match at {
        Place::Point(x, y) => (x, y),
        Place::Bus { y, x0, x1 } => {
            let ox = match other {
                Place::Point(x, _) => x,
                Place::Bus { x0: a, x1: b, .. } => 0.5 * (a.max(x0) + b.min(x1)),
            };
            (ox.clamp(x0, x1), y)
        }
    }
}

/// The drawing of netlist `n` as the page takes it (`circuit`: `main` or `aux`):
/// size, layout name, buses, junction dots and every part with its route and symbol.
pub fn schematic(n: &Netlist, circuit: &str) -> Value {
    let parts = parts(n);
    let hand = hand_layout(n);
    let (width, height, places, routes): (f64, f64, Vec<Place>, &[Route]) = match hand {
        Some(l) => {
            let places = n
                .nodes
                .iter()
                .map(|name| {
                    l.nodes
                        .iter()
                        .find(|(k, _)| k == name)
                        .map_or(Place::Point(0.0, 0.0), |(_, p)| *p)
                })
                .collect();
            (l.width, l.height, places, l.routes)
        }
        None => {
            let (w, h, p) = grid(n, &parts);
            (w, h, p, &[])
        }
    };
    let mut used: Vec<((i64, i64), (i64, i64))> = vec![];
    let mut out = vec![];
    for p in &parts {
        let (a, b) = (places[p.from.0], places[p.to.0]);
        let (pa, pb) = (attach(a, b), attach(b, a));
        let key = p.key();
        let (from, to) = (&n.nodes[p.from.0], &n.nodes[p.to.0]);
        let route = routes
            .iter()
            .find(|r| r.0 == key && ((r.1 == from && r.2 == to) || (r.1 == to && r.2 == from)));
        let mut pts = vec![pa];
        let mut frac = 0.5;
        match route {
            Some(r) => {
                // the route's points run from its first node to its second
                let mut via: Vec<(f64, f64)> = r.3.to_vec();
                if r.1 != from {
                    via.reverse();
                }
                pts.extend(via);
                frac = r.4;
            }
            None => {
                let q = |v: (f64, f64)| ((v.0 * 10.0) as i64, (v.1 * 10.0) as i64);
                let twin = used
                    .iter()
                    .filter(|u| **u == (q(pa), q(pb)) || **u == (q(pb), q(pa)))
                    .count();
                used.push((q(pa), q(pb)));
                if twin > 0 {
                    // a parallel part: offset sideways so the symbols do not overlap
                    let dx = 40.0 * twin as f64;
                    pts.push((pa.0 + dx, pa.1));
                    pts.push((pb.0 + dx, pb.1));
                } else if pa.0 != pb.0 && pa.1 != pb.1 {
                    pts.push((pb.0, pa.1));
                }
            }
        }
        pts.push(pb);
        // the symbol on the longest segment, pointing along it
        let (mut best, mut len) = (0, -1.0);
        for (i, w) in pts.windows(2).enumerate() {
            let l = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
            if l > len + 1e-9 {
                (best, len) = (i, l);
            }
        }
        let (s, e) = (pts[best], pts[best + 1]);
        let at = (s.0 + frac * (e.0 - s.0), s.1 + frac * (e.1 - s.1));
        let angle_deg = (e.1 - s.1).atan2(e.0 - s.0).to_degrees().round();
        out.push(json!({
            "key": key, "element": p.element, "contact": p.contact, "symbol": p.symbol,
            "from": from, "to": to,
            "points": pts.iter().map(|(x, y)| [x, y]).collect::<Vec<_>>(),
            "at": [at.0, at.1], "angle_deg": angle_deg,
        }));
    }
    let buses: Vec<Value> = places
        .iter()
        .zip(&n.nodes)
        .filter_map(|(p, name)| match p {
            Place::Bus { y, x0, x1 } => Some(json!({"node": name, "y": y, "x0": x0, "x1": x1})),
            Place::Point(..) => None,
        })
        .collect();
    let points: Vec<Value> = places
        .iter()
        .zip(&n.nodes)
        .filter_map(|(p, name)| match p {
            Place::Point(x, y) => Some(json!({"node": name, "x": x, "y": y})),
            Place::Bus { .. } => None,
        })
        .collect();
    json!({
        "circuit": circuit, "name": n.name,
        "layout": hand.map_or("grid", |l| l.name),
        "width": width, "height": height,
        "buses": buses, "nodes": points, "parts": out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all_builtin() -> Vec<Netlist> {
        sbs_circuit::builtin::names()
            .map(|n| sbs_sim::runner::load_circuit(n).unwrap())
            .collect()
    }

    fn parts_of(v: &Value) -> &Vec<Value> {
        v["parts"].as_array().unwrap()
    }

    #[test]
    fn every_builtin_circuit_is_hand_laid_and_every_element_is_drawn() {
        for n in all_builtin() {
            let v = schematic(&n, "main");
            assert_ne!(v["layout"], "grid", "{}: a hand layout", n.name);
            for e in &n.elements {
                assert!(
                    parts_of(&v).iter().any(|p| p["element"] == e.name.as_str()),
                    "{}: {} drawn",
                    n.name,
                    e.name
                );
            }
            // a contactor: its coil and each contact; a button: each contact
            for e in &n.elements {
                let want = match &e.kind {
                    ElementKind::Contactor(c) => 1 + c.contacts.len(),
                    ElementKind::Button(b) => b.contacts.len(),
                    _ => 1,
                };
                let got = parts_of(&v)
                    .iter()
                    .filter(|p| p["element"] == e.name.as_str())
                    .count();
                assert_eq!(got, want, "{}: {}", n.name, e.name);
            }
        }
    }

    #[test]
    fn symbols_of_a_hand_layout_stand_apart_and_inside_the_drawing() {
        // the page draws a symbol 24 units long: two closer than 20 would overlap
        for n in all_builtin() {
            let v = schematic(&n, "main");
            let (w, h) = (v["width"].as_f64().unwrap(), v["height"].as_f64().unwrap());
            let at: Vec<(f64, f64, String)> = parts_of(&v)
                .iter()
                .map(|p| {
                    (
                        p["at"][0].as_f64().unwrap(),
                        p["at"][1].as_f64().unwrap(),
                        p["key"].as_str().unwrap().to_string(),
                    )
                })
                .collect();
            for (i, a) in at.iter().enumerate() {
                assert!(
                    a.0 >= 10.0 && a.0 <= w - 10.0 && a.1 >= 10.0 && a.1 <= h - 10.0,
                    "{}: {a:?}",
                    n.name
                );
                for b in &at[i + 1..] {
                    let d = (a.0 - b.0).hypot(a.1 - b.1);
                    assert!(d >= 20.0, "{}: {} and {} {d:.1} apart", n.name, a.2, b.2);
                }
            }
        }
    }

    #[test]
    fn each_part_runs_between_its_nodes_places_in_straight_segments() {
        for n in all_builtin() {
            let v = schematic(&n, "main");
            let place = |node: &str| -> Option<(f64, f64)> {
                v["nodes"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|p| p["node"] == node)
                    .map(|p| (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap()))
            };
            for p in parts_of(&v) {
                let pts: Vec<(f64, f64)> = p["points"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|q| (q[0].as_f64().unwrap(), q[1].as_f64().unwrap()))
                    .collect();
                // ends at the nodes (a bus end lies on its bus's line)
                for (end, node) in [(pts[0], &p["from"]), (pts[pts.len() - 1], &p["to"])] {
                    match place(node.as_str().unwrap()) {
                        Some(q) => assert_eq!(end, q, "{}: {}", n.name, p["key"]),
                        None => {
                            let bus = v["buses"]
                                .as_array()
                                .unwrap()
                                .iter()
                                .find(|b| b["node"] == *node)
                                .unwrap();
                            assert_eq!(end.1, bus["y"].as_f64().unwrap(), "{}: {}", n.name, p["key"]);
                        }
                    }
                }
                // wires run across or down, never at a slant
                for w in pts.windows(2) {
                    assert!(
                        w[0].0 == w[1].0 || w[0].1 == w[1].1,
                        "{}: {} {w:?}",
                        n.name,
                        p["key"]
                    );
                }
            }
        }
    }

    #[test]
    fn a_user_netlist_with_other_node_names_gets_the_grid() {
        let text = "[circuit]\nname = \"mine\"\nground = \"0\"\nnodes = [\"0\", \"plus\", \"k\"]\n\
                    [[supply]]\nname = \"V\"\nplus = \"plus\"\nminus = \"0\"\nvoltage_v = 12.0\n\
                    [[sensor]]\nname = \"P3\"\nfrom = \"plus\"\nto = \"k\"\nposition_mm = 0.0\nwindow_mm = 4.0\n\
                    [[solenoid]]\nname = \"SA\"\nfrom = \"k\"\nto = \"0\"\nresistance_ohm = 18.0\ninductance_h = 0.18\n";
        let n = Netlist::parse(text, "mine.toml").unwrap();
        let v = schematic(&n, "main");
        assert_eq!(v["layout"], "grid");
        assert_eq!(parts_of(&v).len(), 3);
        // the supply's plus on the first row, the sensor's far end on the next
        let y = |node: &str| {
            v["nodes"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p["node"] == node)
                .unwrap()["y"]
                .as_f64()
                .unwrap()
        };
        assert!(y("k") > y("plus"));
    }
}
