//! The graph of a run — which nodes, which topics, who publishes and who subscribes — as text, as DOT for
//! Graphviz, and as a self-contained SVG (nodes on a circle, one arrow per publisher → subscriber pair
//! labelled with the topic), like ROS's `rqt_graph`.

use std::fmt::Write;

use serde::{Deserialize, Serialize};

use crate::msg::{MessageKind, Qos};

/// A node of the graph.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraphNode {
    /// Its name.
    pub name: String,
    /// Topics it subscribes to.
    pub subscribes: Vec<String>,
    /// Topics it publishes.
    pub publishes: Vec<String>,
    /// Its tick period, seconds.
    pub period_s: Option<f64>,
}

/// A topic of the graph.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraphTopic {
    /// Its name.
    pub name: String,
    /// What it carries.
    pub kind: MessageKind,
    /// Its QoS.
    pub qos: Qos,
}

/// An edge: `from` publishes `topic`, which `to` subscribes to.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Edge {
    /// Publisher.
    pub from: String,
    /// Subscriber.
    pub to: String,
    /// Topic.
    pub topic: String,
}

/// Nodes and topics.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Graph {
    /// The nodes, in the order they were added.
    pub nodes: Vec<GraphNode>,
    /// The topics, by name.
    pub topics: Vec<GraphTopic>,
}

impl Graph {
    /// Publisher → subscriber edges, sorted.
    pub fn edges(&self) -> Vec<Edge> {
        let mut out = Vec::new();
        for p in &self.nodes {
            for t in &p.publishes {
                for s in self.nodes.iter().filter(|s| s.subscribes.contains(t)) {
                    out.push(Edge { from: p.name.clone(), to: s.name.clone(), topic: t.clone() });
                }
            }
        }
        out.sort();
        out
    }

    /// A text description: each node with its period, inputs and outputs, then each topic with its kind,
    /// QoS, publishers and subscribers.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "nodes ({}):", self.nodes.len());
        for n in &self.nodes {
            let period = n.period_s.map_or("on messages".to_string(), |p| format!("every {p} s"));
            let _ = writeln!(s, "  {} ({period})", n.name);
            let _ = writeln!(s, "    subscribes: {}", list(&n.subscribes));
            let _ = writeln!(s, "    publishes:  {}", list(&n.publishes));
        }
        let _ = writeln!(s, "topics ({}):", self.topics.len());
        for t in &self.topics {
            let pubs: Vec<String> =
                self.nodes.iter().filter(|n| n.publishes.contains(&t.name)).map(|n| n.name.clone()).collect();
            let subs: Vec<String> = self
                .nodes
                .iter()
                .filter(|n| n.subscribes.contains(&t.name))
                .map(|n| n.name.clone())
                .collect();
            let _ = writeln!(
                s,
                "  {} [{:?}; {:?}, {:?}, depth {}]: {} -> {}",
                t.name,
                t.kind,
                t.qos.reliability,
                t.qos.durability,
                t.qos.depth,
                list(&pubs),
                list(&subs)
            );
        }
        s
    }

    /// Graphviz DOT: nodes as ellipses, an edge per publisher → subscriber pair labelled with the topic.
    pub fn to_dot(&self) -> String {
        let mut s =
            String::from("digraph hri {\n  rankdir=LR;\n  node [shape=ellipse, fontname=\"Helvetica\"];\n");
        for n in &self.nodes {
            let _ = writeln!(s, "  \"{}\";", escape(&n.name));
        }
        for e in self.edges() {
            let _ = writeln!(
                s,
                "  \"{}\" -> \"{}\" [label=\"{}\"];",
                escape(&e.from),
                escape(&e.to),
                escape(&e.topic)
            );
        }
        s.push_str("}\n");
        s
    }

    /// An SVG drawing: nodes on a circle, arrows from publisher to subscriber with the topics' names.
    pub fn to_svg(&self) -> String {
        let n = self.nodes.len().max(1) as f64;
        let (w, h, r) = (1100.0, 900.0, 330.0);
        let pos = |i: usize| {
            let a = std::f64::consts::TAU * i as f64 / n - std::f64::consts::FRAC_PI_2;
            (w / 2.0 + r * 1.25 * a.cos(), h / 2.0 + r * a.sin())
        };
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"Helvetica,Arial,sans-serif\">\n<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"10\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" orient=\"auto\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"#555\"/></marker></defs>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        );
        let index = |name: &str| self.nodes.iter().position(|x| x.name == name).unwrap_or(0);
        // One arrow per node pair, labelled with all its topics.
        let mut pairs: Vec<((usize, usize), Vec<String>)> = Vec::new();
        for e in self.edges() {
            let key = (index(&e.from), index(&e.to));
            match pairs.iter_mut().find(|(k, _)| *k == key) {
                Some((_, topics)) => topics.push(e.topic),
                None => pairs.push((key, vec![e.topic])),
            }
        }
        for ((a, b), topics) in &pairs {
            let ((x0, y0), (x1, y1)) = (pos(*a), pos(*b));
            let (dx, dy) = (x1 - x0, y1 - y0);
            let len = (dx * dx + dy * dy).sqrt().max(1.0);
            let (ux, uy) = (dx / len, dy / len);
            // Offset the two directions of a pair so that they do not overlap; stop at the ellipses.
            let (ox, oy) = (-uy * 6.0, ux * 6.0);
            let (sx, sy, ex, ey) =
                (x0 + ux * 70.0 + ox, y0 + uy * 28.0 + oy, x1 - ux * 70.0 + ox, y1 - uy * 28.0 + oy);
            let _ = writeln!(
                s,
                "<line x1=\"{sx:.1}\" y1=\"{sy:.1}\" x2=\"{ex:.1}\" y2=\"{ey:.1}\" stroke=\"#555\" stroke-width=\"1.2\" marker-end=\"url(#arrow)\"/>"
            );
            let (mx, my) = (sx + (ex - sx) * 0.4, sy + (ey - sy) * 0.4);
            let _ = writeln!(
                s,
                "<text x=\"{mx:.1}\" y=\"{my:.1}\" font-size=\"11\" fill=\"#1f4e9c\" text-anchor=\"middle\">{}</text>",
                escape_xml(&topics.join(", "))
            );
        }
        for (i, node) in self.nodes.iter().enumerate() {
            let (x, y) = pos(i);
            let _ = writeln!(
                s,
                "<ellipse cx=\"{x:.1}\" cy=\"{y:.1}\" rx=\"70\" ry=\"28\" fill=\"#eef3fb\" stroke=\"#1f4e9c\" stroke-width=\"1.5\"/>\n<text x=\"{x:.1}\" y=\"{:.1}\" font-size=\"14\" text-anchor=\"middle\">{}</text>",
                y + 5.0,
                escape_xml(&node.name)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

fn list(v: &[String]) -> String {
    if v.is_empty() { "-".into() } else { v.join(", ") }
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

fn escape_xml(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
