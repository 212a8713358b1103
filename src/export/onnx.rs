//! The few ONNX messages a policy file needs, written by hand in protocol-buffer wire format
//! (field numbers from `onnx.proto`): a model with one graph of `Cast`, `Sub`, `Div`, `Clip`,
//! `MatMul`, `Add` and activation nodes, float and double initialisers, and one input and one
//! output with a symbolic batch dimension.

/// ONNX IR version written (IR 8: ONNX 1.10 and later read it).
pub const IR_VERSION: u64 = 8;
/// The default-domain operator set the nodes bind to.
pub const OPSET: u64 = 13;

/// `TensorProto.DataType` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataType {
    /// float32.
    Float = 1,
    /// float64.
    Double = 11,
}

/// Protocol-buffer encoding of one message.
#[derive(Default)]
struct Message(Vec<u8>);

impl Message {
    fn varint(&mut self, mut v: u64) {
        loop {
            let byte = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                self.0.push(byte);
                return;
            }
            self.0.push(byte | 0x80);
        }
    }

    fn key(&mut self, field: u32, wire: u8) {
        self.varint((u64::from(field) << 3) | u64::from(wire));
    }

    /// A varint field (int32, int64, enum).
    fn int(&mut self, field: u32, v: u64) -> &mut Self {
        self.key(field, 0);
        self.varint(v);
        self
    }

    /// A length-delimited field (string, bytes, message).
    fn bytes(&mut self, field: u32, b: &[u8]) -> &mut Self {
        self.key(field, 2);
        self.varint(b.len() as u64);
        self.0.extend_from_slice(b);
        self
    }

    fn string(&mut self, field: u32, s: &str) -> &mut Self {
        self.bytes(field, s.as_bytes())
    }

    fn message(&mut self, field: u32, m: &Message) -> &mut Self {
        self.bytes(field, &m.0)
    }
}

/// A node: `op_type` from `inputs` to `outputs`.
pub struct Node {
    /// Operator.
    pub op: &'static str,
    /// Input value names.
    pub inputs: Vec<String>,
    /// Output value names.
    pub outputs: Vec<String>,
    /// Integer attributes (name, value).
    pub int_attrs: Vec<(&'static str, i64)>,
}

/// A constant tensor.
pub struct Initializer {
    /// Value name.
    pub name: String,
    /// Shape.
    pub dims: Vec<usize>,
    /// Element type and little-endian bytes.
    pub data: (DataType, Vec<u8>),
}

impl Initializer {
    /// A float32 tensor.
    pub fn f32(name: &str, dims: &[usize], values: &[f32]) -> Initializer {
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        Initializer::of(name, dims, (DataType::Float, bytes), values.len())
    }

    /// A float64 tensor.
    pub fn f64(name: &str, dims: &[usize], values: &[f64]) -> Initializer {
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        Initializer::of(name, dims, (DataType::Double, bytes), values.len())
    }

    fn of(name: &str, dims: &[usize], data: (DataType, Vec<u8>), count: usize) -> Initializer {
        assert_eq!(dims.iter().product::<usize>(), count, "shape and data");
        Initializer {
            name: name.to_owned(),
            dims: dims.to_vec(),
            data,
        }
    }
}

/// A float32 graph input or output of shape [`batch`, `width`].
pub struct Io {
    /// Value name.
    pub name: String,
    /// Values per row.
    pub width: usize,
    /// Description.
    pub doc: String,
}

/// A whole model.
pub struct Model {
    /// Graph name.
    pub name: String,
    /// Model description.
    pub doc: String,
    /// Nodes in topological order.
    pub nodes: Vec<Node>,
    /// Constants.
    pub initializers: Vec<Initializer>,
    /// The input.
    pub input: Io,
    /// The output.
    pub output: Io,
    /// Metadata (key, value).
    pub metadata: Vec<(String, String)>,
}

fn value_info(io: &Io) -> Message {
    // TensorShapeProto.Dimension: dim_param "batch", then dim_value width.
    let mut batch = Message::default();
    batch.string(2, "batch");
    let mut width = Message::default();
    width.int(1, io.width as u64);
    let mut shape = Message::default();
    shape.message(1, &batch).message(1, &width);
    let mut tensor = Message::default();
    tensor.int(1, DataType::Float as u64).message(2, &shape);
    let mut ty = Message::default();
    ty.message(1, &tensor);
    let mut v = Message::default();
    v.string(1, &io.name).message(2, &ty).string(3, &io.doc);
    v
}

impl Model {
    /// The `.onnx` file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut graph = Message::default();
        for (k, n) in self.nodes.iter().enumerate() {
            let mut node = Message::default();
            for i in &n.inputs {
                node.string(1, i);
            }
            for o in &n.outputs {
                node.string(2, o);
            }
            node.string(3, &format!("{}_{k}", n.op)).string(4, n.op);
            for (name, v) in &n.int_attrs {
                let mut a = Message::default();
                // AttributeProto: name 1, i 3, type 20 (INT = 2).
                a.string(1, name).int(3, *v as u64).int(20, 2);
                node.message(5, &a);
            }
            graph.message(1, &node);
        }
        graph.string(2, &self.name);
        for t in &self.initializers {
            let mut m = Message::default();
            for &d in &t.dims {
                m.int(1, d as u64);
            }
            m.int(2, t.data.0 as u64)
                .string(8, &t.name)
                .bytes(9, &t.data.1);
            graph.message(5, &m);
        }
        graph.message(11, &value_info(&self.input));
        graph.message(12, &value_info(&self.output));
        let mut opset = Message::default();
        opset.string(1, "").int(2, OPSET);
        let mut model = Message::default();
        model
            .int(1, IR_VERSION)
            .string(2, "soccer_engine")
            .string(3, env!("CARGO_PKG_VERSION"))
            .string(6, &self.doc)
            .message(7, &graph)
            .message(8, &opset);
        for (k, v) in &self.metadata {
            let mut e = Message::default();
            e.string(1, k).string(2, v);
            model.message(14, &e);
        }
        model.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_and_keys_follow_the_wire_format() {
        let mut m = Message::default();
        m.int(1, 300);
        // key (1 << 3 | 0) = 0x08, 300 = 0xac 0x02.
        assert_eq!(m.0, [0x08, 0xac, 0x02]);
        let mut s = Message::default();
        s.string(2, "ab");
        assert_eq!(s.0, [0x12, 2, b'a', b'b']);
        let mut big = Message::default();
        big.int(20, 2);
        // Field 20, wire 0: (20 << 3) = 160 = 0xa0 0x01.
        assert_eq!(big.0, [0xa0, 0x01, 2]);
    }
}
