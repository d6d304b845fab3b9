//! Conformance with the stock CMU IPC 3.9.1, from wire traces recorded between the stock
//! `central` and stock C modules (`tests/data/ipc-traces/`, README there):
//!
//! - central side: the C modules' frames are replayed to prrt's central, and every frame it
//!   sends back must match the stock central's, ignoring only what is allocated (message ids,
//!   dispatch ids).
//! - module side: prrt's client meets a central that answers with the stock central's
//!   recorded frames (class-0 greetings and replies, class-11 forwarded replies, the message
//!   name only on first delivery) and must connect, receive, acknowledge, query and respond.

use prrt::ipc::central::{Central, CentralConfig};
use prrt::ipc::client::{Client, Event};
use prrt::ipc::trace::{self, Dir, Entry, Event as Ev, RawFrame};
use prrt::ipc::{ByteOrder, Format, Frame, Value, decode, decode_envelope};
use std::collections::HashMap;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::Duration;

fn load(name: &str) -> Vec<Entry> {
    let p = format!("{}/tests/data/ipc-traces/{name}", env!("CARGO_MANIFEST_DIR"));
    trace::parse(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

fn start_central() -> String {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap().to_string();
    std::thread::spawn(move || Central::new(CentralConfig::default()).serve(l));
    addr
}

fn read_raw(s: &mut TcpStream) -> Result<RawFrame, String> {
    let f = Frame::read_from(s, 1 << 20).map_err(|e| e.to_string())?;
    Ok(RawFrame::from_frame(&f))
}

/// What differs legitimately between two centrals: the ids they allocate. Maps the stock
/// central's ids to prrt's as the replay learns them.
#[derive(Default)]
struct Ids {
    msg: HashMap<i32, i32>,
    dispatch: HashMap<i32, i32>,
}

impl Ids {
    fn msg(&self, stock: i32) -> i32 {
        *self.msg.get(&stock).unwrap_or(&stock)
    }
    fn dispatch(&self, stock: i32) -> i32 {
        *self.dispatch.get(&stock).unwrap_or(&stock)
    }
}

/// Replay the module side of `file` to prrt's central and compare every frame it sends.
/// Returns how many central frames were compared.
fn replay_modules_against_prrt_central(file: &str) -> usize {
    let entries = load(file);
    let addr = start_central();
    let mut socks: HashMap<u32, TcpStream> = HashMap::new();
    // Per connection: ref of each msgInfo query (its reply carries an allocated id), and the
    // stock id of msgInfo itself (the greeting).
    let mut info_refs: std::collections::HashSet<(u32, i32)> = Default::default();
    let mut stock_info_id = 0;
    let mut ids = Ids::default();
    let mut compared = 0;
    for (n, e) in entries.iter().enumerate() {
        let at = format!("{file} entry {n} (t = {}, conn{})", e.t, e.conn);
        match &e.event {
            Ev::Open => {
                let s = TcpStream::connect(&addr).unwrap();
                s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
                socks.insert(e.conn, s);
            }
            Ev::Greeting(stock) => {
                let mut b = [0u8; 4];
                socks.get_mut(&e.conn).unwrap().read_exact(&mut b).unwrap();
                stock_info_id = *stock;
                ids.msg.insert(*stock, i32::from_be_bytes(b));
            }
            Ev::Frame(Dir::ToCentral, rec) => {
                let mut f = rec.clone();
                match rec.class() {
                    3 | 6 | 15 => f.words[3] = ids.msg(rec.intent()),
                    _ => f.words[5] = ids.dispatch(rec.dispatch()),
                }
                f.words[2] = ids.dispatch(rec.parent());
                if rec.class() == 3 && rec.intent() == stock_info_id {
                    info_refs.insert((e.conn, rec.msg_ref()));
                }
                socks.get_mut(&e.conn).unwrap().write_all(&f.to_bytes()).unwrap();
            }
            Ev::Frame(Dir::ToModule, rec) => {
                let got = read_raw(socks.get_mut(&e.conn).unwrap())
                    .unwrap_or_else(|err| panic!("{at}: expected {rec:?}, central sent nothing usable: {err}"));
                let mut want = rec.clone();
                let delivery = matches!(rec.class(), 3 | 15) && rec.intent() >= 0;
                if delivery {
                    // A delivery: central allocates its dispatch id.
                    ids.dispatch.insert(rec.msg_ref(), got.msg_ref());
                    want.words[6] = got.msg_ref();
                } else if rec.class() == 11 {
                    // A forwarded reply carries the responder's reference to its delivery.
                    want.words[2] = ids.dispatch(rec.parent());
                    want.words[5] = ids.dispatch(rec.dispatch());
                }
                if rec.class() == 0
                    && rec.intent() == -4
                    && info_refs.contains(&(e.conn, rec.msg_ref()))
                    && rec.data.len() >= 5
                    && rec.data[0] != 0
                {
                    // A msgInfo reply: the id it reports is allocated.
                    let id = |d: &[u8]| i32::from_le_bytes([d[1], d[2], d[3], d[4]]);
                    assert!(got.data.len() >= 5, "{at}: short msgInfo reply {got:?}");
                    ids.msg.insert(id(&rec.data), id(&got.data));
                    want.data[1..5].copy_from_slice(&got.data[1..5]);
                }
                assert_eq!(got, want, "{at}: central's frame differs from the stock central's");
                compared += 1;
            }
            Ev::Eof(Dir::ToCentral) => {
                if let Some(s) = socks.get(&e.conn) {
                    let _ = s.shutdown(std::net::Shutdown::Write);
                }
            }
            Ev::Eof(Dir::ToModule) => {
                let s = socks.get_mut(&e.conn).unwrap();
                let mut rest = Vec::new();
                let r = s.read_to_end(&mut rest);
                assert!(
                    r.is_ok() && rest.is_empty(),
                    "{at}: central sent {rest:?} after the stock central closed ({r:?})"
                );
            }
        }
    }
    compared
}

#[test]
fn stock_c_modules_get_the_stock_centrals_replies_from_prrts_central() {
    // Publisher, subscriber, querier and responder: connect handshake with every built-in
    // libipc queries, definitions, handlers, the broadcast-list watch, broadcasts with the
    // name on first delivery only, a query routed to its responder and back, clean closes.
    let n = replay_modules_against_prrt_central("c_modules_real_central.log");
    eprintln!("{n} frames of prrt's central equal the stock central's");
    assert!(n > 150, "only {n} frames compared");
}

/// The stock central's side of a recorded conversation, indexed so that it can answer a
/// module that is not libipc: replies by (message id, query data), and the deliveries it
/// made to each handler.
struct StockCentral {
    greeting: i32,
    greeting_frames: Vec<RawFrame>,
    /// (message id, query data, reply) for every query central answered.
    replies: Vec<(i32, Vec<u8>, RawFrame)>,
    /// Message name -> the deliveries (broadcasts or queries) made to its handler on `conn`.
    deliveries: HashMap<String, Vec<RawFrame>>,
    /// What the recorded module answered to each query delivery, by the delivery's ref.
    answers: Vec<RawFrame>,
}

fn str_at(d: &[u8], at: usize) -> Option<(String, usize)> {
    let n = i32::from_le_bytes(d.get(at..at + 4)?.try_into().ok()?) as usize;
    if n == 0 {
        return Some((String::new(), at + 5));
    }
    Some((String::from_utf8(d.get(at + 4..at + 4 + n)?.to_vec()).ok()?, at + 4 + n))
}

impl StockCentral {
    fn from_trace(entries: &[Entry], conn: u32) -> StockCentral {
        let mut sc = StockCentral {
            greeting: 0,
            greeting_frames: vec![],
            replies: vec![],
            deliveries: HashMap::new(),
            answers: vec![],
        };
        let mut asked: HashMap<(u32, i32), (i32, Vec<u8>)> = HashMap::new();
        let mut handler_msg: HashMap<i32, String> = HashMap::new();
        for e in entries {
            match &e.event {
                Ev::Greeting(g) if e.conn == conn => sc.greeting = *g,
                Ev::Frame(Dir::ToCentral, f) => {
                    if f.class() == 3 {
                        asked.insert((e.conn, f.msg_ref()), (f.intent(), f.data.clone()));
                    }
                    if e.conn == conn && f.class() == 6 && f.data.len() > 8 {
                        // A handler registration {int id, string message, string handler}.
                        let hid = i32::from_le_bytes(f.data[..4].try_into().unwrap());
                        if let Some((m, _)) = str_at(&f.data, 4) {
                            handler_msg.insert(hid, m);
                        }
                    }
                    if e.conn == conn && f.class() == 11 {
                        sc.answers.push(f.clone());
                    }
                }
                Ev::Frame(Dir::ToModule, f) => {
                    if f.intent() == 0 && f.class() == 0 && e.conn == conn {
                        sc.greeting_frames.push(f.clone());
                    } else if f.intent() == -4 {
                        if let Some((id, data)) = asked.get(&(e.conn, f.msg_ref())) {
                            sc.replies.push((*id, data.clone(), f.clone()));
                        }
                    } else if e.conn == conn
                        && let Some(m) = handler_msg.get(&f.intent())
                    {
                        sc.deliveries.entry(m.clone()).or_default().push(f.clone());
                    }
                }
                _ => {}
            }
        }
        sc
    }

    /// The recorded reply to the `nth` time a query is asked: the same message and data in
    /// recorded order (the last one once they run out); for a lookup no module recorded with
    /// this data, the last lookup of the same message name; else the same message's first.
    fn reply(&self, id: i32, data: &[u8], nth: usize) -> Option<&RawFrame> {
        let same: Vec<&RawFrame> = self
            .replies
            .iter()
            .filter(|r| r.0 == id && r.1 == data)
            .map(|r| &r.2)
            .collect();
        if let Some(r) = same.get(nth.min(same.len().saturating_sub(1))) {
            return Some(r);
        }
        if id == self.greeting {
            let name = str_at(data, 0).map(|x| x.0);
            return self
                .replies
                .iter()
                .rev()
                .find(|r| r.0 == id && str_at(&r.1, 0).map(|x| x.0) == name)
                .map(|r| &r.2);
        }
        self.replies.iter().find(|r| r.0 == id).map(|r| &r.2)
    }
}

/// What the module did, as the stock-replaying central saw it.
#[derive(Default, Debug)]
struct Seen {
    acks: usize,
    replies: Vec<RawFrame>,
    deliveries: usize,
    unanswered: Vec<String>,
}

/// Serve one module with the stock central's recorded frames, pushing up to `limit`
/// recorded deliveries to each handler it registers.
fn stock_central(sc: StockCentral, limit: usize) -> (String, std::thread::JoinHandle<Seen>) {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap().to_string();
    let h = std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut seen = Seen::default();
        s.write_all(&sc.greeting.to_be_bytes()).unwrap();
        for f in &sc.greeting_frames {
            s.write_all(&f.to_bytes()).unwrap();
        }
        let mut queue: std::collections::VecDeque<RawFrame> = Default::default();
        let mut waiting_ack = false;
        let mut asked: HashMap<(i32, Vec<u8>), usize> = HashMap::new();
        loop {
            if !waiting_ack && let Some(d) = queue.pop_front() {
                s.write_all(&d.to_bytes()).unwrap();
                seen.deliveries += 1;
                waiting_ack = true;
            }
            let Ok(f) = read_raw(&mut s) else { return seen };
            match f.class() {
                3 => match sc.reply(f.intent(), &f.data, {
                    let k = asked.entry((f.intent(), f.data.clone())).or_default();
                    *k += 1;
                    *k - 1
                }) {
                    Some(r) => {
                        let mut r = r.clone();
                        r.words[6] = f.msg_ref();
                        s.write_all(&r.to_bytes()).unwrap();
                    }
                    None => seen
                        .unanswered
                        .push(format!("query id {} data {:?}", f.intent(), f.data)),
                },
                6 if f.data.len() > 8 => {
                    let hid = i32::from_le_bytes(f.data[..4].try_into().unwrap());
                    if let Some((m, _)) = str_at(&f.data, 4)
                        && let Some(ds) = sc.deliveries.get(&m)
                    {
                        for d in ds.iter().take(limit) {
                            let mut d = d.clone();
                            d.words[3] = hid;
                            queue.push_back(d);
                        }
                    }
                }
                12 => {
                    seen.acks += 1;
                    waiting_ack = false;
                }
                11 => {
                    seen.replies.push(f);
                    waiting_ack = false;
                }
                _ => {}
            }
        }
    });
    (addr, h)
}

fn field(v: &Value, i: usize) -> Value {
    let Value::Struct(f) = v else {
        panic!("{v:?} is not a struct")
    };
    f[i].clone()
}

#[test]
fn prrts_client_takes_the_stock_centrals_frames_as_robot_sim_does() {
    // The stock central's side of robot-sim's connection, with the velocity commands a C
    // module published (libipc's marshalling, the message name in every delivery).
    let sc = StockCentral::from_trace(&load("c_robot_client_real_central.log"), 1);
    let expected = sc.deliveries["carmen_base_velocity"].len().min(8);
    assert!(expected >= 5);
    let (addr, central) = stock_central(sc, 8);
    let mut c = Client::connect(&addr, "prrt_robot_sim", Duration::from_secs(5)).unwrap();
    c.define("carmen_base_velocity", "{double,double,double,string}")
        .unwrap();
    c.define(
        "carmen_base_odometry",
        "{double,double,double,double,double,double,double,string}",
    )
    .unwrap();
    c.subscribe("carmen_base_velocity").unwrap();
    let mut got = Vec::new();
    while got.len() < expected {
        match c.next_event(Duration::from_secs(5)).unwrap() {
            Some(Event::Message { name, value }) => {
                assert_eq!(name, "carmen_base_velocity");
                got.push(value);
            }
            Some(other) => panic!("unexpected {other:?}"),
            None => panic!("{} of {expected} commands arrived", got.len()),
        }
    }
    // What the C module sent: tv 0.5 m/s, rv 0.2 rad/s, from host c_robot.
    for v in &got {
        assert_eq!(field(v, 0), Value::Double(0.5));
        assert_eq!(field(v, 1), Value::Double(0.2));
        assert_eq!(field(v, 3), Value::Str("c_robot".into()));
    }
    c.close().unwrap();
    let seen = central.join().unwrap();
    assert_eq!(seen.acks, expected, "every delivery is acknowledged");
    assert!(seen.unanswered.is_empty(), "{:?}", seen.unanswered);
}

#[test]
fn prrts_client_subscribes_queries_and_responds_through_the_stock_central() {
    let entries = load("c_modules_real_central.log");
    // As c_sub (conn 1): the C publisher's broadcasts, the name only on the first delivery.
    let sc = StockCentral::from_trace(&entries, 1);
    let n_loco = sc.deliveries["ctest_loco"].len();
    let (addr, central) = stock_central(sc, 100);
    let mut c = Client::connect(&addr, "c_sub", Duration::from_secs(5)).unwrap();
    let loco = "{int, <double:1>, [int:3], string, {double, double}, char, short, float}";
    c.define("ctest_loco", loco).unwrap();
    c.subscribe("ctest_loco").unwrap();
    let mut strings = Vec::new();
    for _ in 0..n_loco {
        match c.next_event(Duration::from_secs(5)).unwrap() {
            Some(Event::Message { name, value }) => {
                assert_eq!(name, "ctest_loco");
                strings.push(field(&value, 3));
            }
            other => panic!("expected a ctest_loco delivery, got {other:?}"),
        }
    }
    // The C publisher alternates "hello" and the empty string (length 0 and its filler byte).
    for (i, s) in strings.iter().enumerate() {
        assert_eq!(
            *s,
            Value::Str(if i % 2 == 0 { "hello" } else { "" }.into()),
            "{strings:?}"
        );
    }
    c.close().unwrap();
    let seen = central.join().unwrap();
    assert_eq!((seen.acks, seen.deliveries), (n_loco, n_loco));

    // As c_querier (conn 4): the reply the C responder made, forwarded as class 11.
    let sc = StockCentral::from_trace(&entries, 4);
    let (addr, central) = stock_central(sc, 0);
    let mut q = Client::connect(&addr, "c_querier", Duration::from_secs(5)).unwrap();
    let r = q
        .query(
            "ctest_query",
            &Value::Struct(vec![Value::Int(1), Value::Str("ping".into())]),
            "ctest_reply",
        )
        .unwrap();
    assert_eq!(field(&r, 2), Value::Str("echo:ping".into()));
    q.close().unwrap();
    assert!(central.join().unwrap().unanswered.is_empty());

    // As c_responder (conn 3): queries delivered with the name first, then without; the
    // replies prrt encodes are byte for byte what the C responder (libipc) sent.
    let sc = StockCentral::from_trace(&entries, 3);
    let recorded = sc.answers.clone();
    let n = sc.deliveries["ctest_query"].len();
    let (addr, central) = stock_central(sc, 100);
    let mut r = Client::connect(&addr, "c_responder", Duration::from_secs(5)).unwrap();
    r.define("ctest_query", "{int, string}").unwrap();
    r.define("ctest_reply", "{int, double, string}").unwrap();
    r.subscribe("ctest_query").unwrap();
    let reply_format = Format::parse("{int, double, string}").unwrap();
    for a in recorded.iter().take(n) {
        let Some(Event::Query { name, token, .. }) = r.next_event(Duration::from_secs(5)).unwrap() else {
            panic!("expected a query delivery");
        };
        assert_eq!(name, "ctest_query");
        let inner = decode_envelope(&a.data, ByteOrder::Little).unwrap();
        let v = decode(&reply_format, inner, ByteOrder::Little).unwrap();
        r.respond(token, "ctest_reply", &v).unwrap();
    }
    r.close().unwrap();
    let seen = central.join().unwrap();
    assert_eq!(seen.replies.len(), n);
    for (got, want) in seen.replies.iter().zip(&recorded) {
        // Same header (the dispatch refs point at each side's own delivery), class data and
        // data as libipc's reply.
        let mut want = want.clone();
        (want.words[2], want.words[5]) = (got.parent(), got.dispatch());
        assert_eq!(*got, want);
    }
}
