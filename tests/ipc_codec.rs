//! The IPC wire codec against byte vectors written by hand from docs/reference/IPC.md, and
//! round trips of random formats and values in both byte orders.

use proptest::prelude::*;
use prrt::ipc::{
    ByteOrder, Class, CodecError, Format, HEADER_LEN, Header, Primitive, Value, decode, decode_envelope, encode,
    encode_envelope,
};

fn be(words: &[i32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_be_bytes()).collect()
}

#[test]
fn header_golden_bytes() {
    // An x86 module's Broadcast: 16 bytes of data, message id 7, its first msg_ref.
    let mut h = Header::new(Class::Broadcast, 7, 0, 16);
    h.data_order = ByteOrder::Little;
    h.class_order = ByteOrder::Little;
    h.msg_ref = 1;
    let want: Vec<u8> = [
        [0, 0, 0, 0],
        [0, 0, 0, 16],
        [0xff, 0xff, 0xff, 0xff],
        [0, 0, 0, 7],
        [0x22, 0, 0, 0x0f],
        [0xff, 0xff, 0xff, 0xff],
        [0, 0, 0, 1],
    ]
    .concat();
    assert_eq!(h.encode().to_vec(), want);
    let back = Header::decode(&h.encode(), 1 << 20).unwrap();
    assert_eq!(back, h);
    // Big-endian data from a SPARC: flags 0x11.
    let mut b = h;
    b.data_order = ByteOrder::Big;
    b.class_order = ByteOrder::Big;
    assert_eq!(b.encode()[16], 0x11);
}

#[test]
fn headers_central_must_refuse() {
    let good = Header::new(Class::Inform, 3, 0, 4).encode();
    let with = |i: usize, v: u8| {
        let mut b = good;
        b[i] = v;
        b
    };
    // Unknown class 7, non-zero alignment byte, bad byte-order nibble, negative length, oversize.
    for (b, why) in [
        (with(19, 7), "unknown message class 7"),
        (with(17, 1), "alignment"),
        (with(16, 0x33), "byte-order"),
        (with(4, 0xff), "negative length"),
    ] {
        let e = Header::decode(&b, 1 << 20).unwrap_err().to_string();
        assert!(e.contains(why), "{e}");
    }
    let big = Header::new(Class::Inform, 3, 0, 2_000_000).encode();
    assert!(Header::decode(&big, 1 << 20).unwrap_err().to_string().contains("limit"));
    assert_eq!(HEADER_LEN, 28);
}

#[test]
fn envelope_format_tree_golden() {
    // IPC.md: `{int, <byte:1>}` = 2,3, 0,1, 5,3,0,5,1.
    let f = Format::parse("{int, <byte:1>}").unwrap();
    assert_eq!(f.tree_bytes(ByteOrder::Big), be(&[2, 3, 0, 1, 5, 3, 0, 5, 1]));
    assert_eq!(
        Format::from_tree_bytes(&be(&[2, 3, 0, 1, 5, 3, 0, 5, 1]), ByteOrder::Big).unwrap(),
        f
    );
    assert_eq!(f.to_string(), "{int, <byte:1>}");
    // The msgInfo reply format: a pointer to a struct with two `format` fields.
    let r = Format::parse("*{int, string, int, format, format}").unwrap();
    let mut want = be(&[3]);
    want.push(b'Z');
    want.extend(be(&[2, 6, 0, 1, 0, 7, 0, 1, 0, 8, 0, 8]));
    assert_eq!(r.tree_bytes(ByteOrder::Big), want);
}

#[test]
fn strings_with_the_empty_filler() {
    let s = Format::Prim(Primitive::String);
    assert_eq!(
        encode(&s, &Value::Str("ab".into()), ByteOrder::Big).unwrap(),
        vec![0, 0, 0, 2, b'a', b'b']
    );
    assert_eq!(
        encode(&s, &Value::Str(String::new()), ByteOrder::Big).unwrap(),
        vec![0, 0, 0, 0, b'Z']
    );
    assert_eq!(
        decode(&s, &[0, 0, 0, 0, b'Z'], ByteOrder::Big).unwrap(),
        Value::Str(String::new())
    );
    assert_eq!(
        decode(&s, &[2, 0, 0, 0, b'h', b'i'], ByteOrder::Little).unwrap(),
        Value::Str("hi".into())
    );
    // {string, string} as the msgInfo query: "base", "".
    let q = Format::parse("{string, string}").unwrap();
    let v = Value::Struct(vec![Value::Str("base".into()), Value::Str(String::new())]);
    assert_eq!(
        encode(&q, &v, ByteOrder::Big).unwrap(),
        [&[0, 0, 0, 4][..], b"base", &[0, 0, 0, 0, b'Z']].concat()
    );
}

#[test]
fn struct_with_a_variable_array_and_a_byte_swapped_payload() {
    let f = Format::parse("{int, <double:1>}").unwrap();
    let v = Value::Struct(vec![
        Value::Int(2),
        Value::Array(vec![Value::Double(1.0), Value::Double(2.0)]),
    ]);
    let le: Vec<u8> = [
        &2i32.to_le_bytes()[..],
        &2i32.to_le_bytes(),
        &1.0f64.to_le_bytes(),
        &2.0f64.to_le_bytes(),
    ]
    .concat();
    assert_eq!(encode(&f, &v, ByteOrder::Little).unwrap(), le);
    // The same value from a big-endian sender: every primitive swapped.
    let be_bytes: Vec<u8> = [
        &2i32.to_be_bytes()[..],
        &2i32.to_be_bytes(),
        &1.0f64.to_be_bytes(),
        &2.0f64.to_be_bytes(),
    ]
    .concat();
    assert_eq!(decode(&f, &be_bytes, ByteOrder::Big).unwrap(), v);
    // Count field and array disagree: refused both ways.
    let bad = Value::Struct(vec![Value::Int(3), Value::Array(vec![Value::Double(1.0)])]);
    assert!(matches!(
        encode(&f, &bad, ByteOrder::Little),
        Err(CodecError::Mismatch(_))
    ));
    let mut lie = le.clone();
    lie[0] = 1;
    assert!(decode(&f, &lie, ByteOrder::Little).is_err());
}

#[test]
fn carmen_velocity_in_its_envelope() {
    let f = Format::parse("{double,double,double,string}").unwrap();
    let v = Value::Struct(vec![
        Value::Double(0.5),
        Value::Double(-0.1),
        Value::Double(12.25),
        Value::Str("atrv".into()),
    ]);
    let env = encode_envelope(&f, &v, ByteOrder::Little).unwrap();
    let n = 3 * 8 + 4 + 4;
    assert_eq!(&env[..8], &[n as u8, 0, 0, 0, n as u8, 0, 0, 0]);
    let user = decode_envelope(&env, ByteOrder::Little).unwrap();
    assert_eq!(decode(&f, user, ByteOrder::Little).unwrap(), v);
    // Counts that disagree, or lie about the data that follows, are refused.
    let mut bad = env.clone();
    bad[4] = 9;
    assert!(matches!(
        decode_envelope(&bad, ByteOrder::Little),
        Err(CodecError::Envelope(_))
    ));
    assert!(decode_envelope(&env[..env.len() - 1], ByteOrder::Little).is_err());
}

#[test]
fn format_strings_parse_print_and_refuse() {
    for s in [
        "int",
        "{int, <byte:1>}",
        "[double:3,4]",
        "*{int, string}",
        "{enum RED, GREEN, BLUE}",
        "{enum : 5}",
        "{int, int, <{float, *string}:1,2>}",
        "carmen_point_t",
    ] {
        let f = Format::parse(s).unwrap();
        assert_eq!(Format::parse(&f.to_string()).unwrap(), f, "{s}");
        assert_eq!(
            Format::from_tree_bytes(&f.tree_bytes(ByteOrder::Little), ByteOrder::Little).unwrap(),
            f
        );
    }
    for (s, why) in [
        ("{int, <byte:2>}", "not an int"),
        ("<byte:1>", "must be a field of a struct"),
        ("{int, double", "expected `}`"),
        ("long", "sizeof(long)"),
        ("[int:0]", "positive number"),
        ("{int} x", "trailing"),
    ] {
        let e = Format::parse(s).unwrap_err().to_string();
        assert!(e.contains(why), "{s}: {e}");
    }
}

/// A random format and a value of it.
fn format_and_value() -> impl Strategy<Value = (Format, Value)> {
    let leaf = prop_oneof![
        any::<i32>().prop_map(|x| (Format::Prim(Primitive::Int), Value::Int(x))),
        any::<u32>().prop_map(|x| (Format::Prim(Primitive::UInt), Value::UInt(x))),
        any::<bool>().prop_map(|x| (Format::Prim(Primitive::Boolean), Value::Bool(x))),
        (-1e6f32..1e6).prop_map(|x| (Format::Prim(Primitive::Float), Value::Float(x))),
        (-1e12f64..1e12).prop_map(|x| (Format::Prim(Primitive::Double), Value::Double(x))),
        any::<u8>().prop_map(|x| (Format::Prim(Primitive::UByte), Value::Byte(x))),
        any::<i16>().prop_map(|x| (Format::Prim(Primitive::Short), Value::Short(x))),
        any::<u16>().prop_map(|x| (Format::Prim(Primitive::UShort), Value::UShort(x))),
        "[a-z]{0,8}".prop_map(|s| (Format::Prim(Primitive::String), Value::Str(s))),
        (0i32..3).prop_map(|x| (
            Format::Enum {
                names: vec!["A".into(), "B".into(), "C".into()],
                max: 2
            },
            Value::Enum(x)
        )),
    ];
    leaf.prop_recursive(4, 32, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 1..4).prop_map(|fv| {
                let (f, v): (Vec<_>, Vec<_>) = fv.into_iter().unzip();
                (Format::Struct(f), Value::Struct(v))
            }),
            (inner.clone(), any::<bool>()).prop_map(|((f, v), some)| {
                (Format::Pointer(Box::new(f)), Value::Pointer(some.then(|| Box::new(v))))
            }),
            (inner.clone(), 1usize..4).prop_map(|((f, v), n)| {
                (
                    Format::FixedArray(Box::new(f), vec![n as i32]),
                    Value::Array(vec![v; n]),
                )
            }),
            (inner, 0usize..4).prop_map(|((f, v), n)| {
                (
                    Format::Struct(vec![
                        Format::Prim(Primitive::Int),
                        Format::VarArray(Box::new(f), vec![1]),
                    ]),
                    Value::Struct(vec![Value::Int(n as i32), Value::Array(vec![v; n])]),
                )
            }),
        ]
    })
}

proptest! {
    #[test]
    fn values_round_trip_in_both_orders((f, v) in format_and_value()) {
        for order in [ByteOrder::Little, ByteOrder::Big] {
            let bytes = encode(&f, &v, order).unwrap();
            prop_assert_eq!(&decode(&f, &bytes, order).unwrap(), &v);
            let env = encode_envelope(&f, &v, order).unwrap();
            prop_assert_eq!(decode_envelope(&env, order).unwrap(), &bytes[..]);
        }
    }

    #[test]
    fn formats_round_trip_as_strings_and_trees((f, _) in format_and_value()) {
        prop_assert_eq!(&Format::parse(&f.to_string()).unwrap(), &f);
        for order in [ByteOrder::Little, ByteOrder::Big] {
            prop_assert_eq!(&Format::from_tree_bytes(&f.tree_bytes(order), order).unwrap(), &f);
        }
    }

    #[test]
    fn frames_from_garbage_are_bounded_and_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..128)) {
        if let Ok(f) = prrt::ipc::Frame::read_from(&mut std::io::Cursor::new(bytes), 64) {
            prop_assert!(f.class_data.len() + f.data.len() <= 64);
        }
    }

    #[test]
    fn garbage_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..64), (f, _) in format_and_value()) {
        let _ = decode(&f, &bytes, ByteOrder::Big);
        let _ = Format::from_tree_bytes(&bytes, ByteOrder::Little);
        let _ = decode_envelope(&bytes, ByteOrder::Little);
    }
}
