//! The in-process transports of `meniscus::comm` (no MPI needed): the seeded self-check on
//! 1 to 4 ranks, determinism, and the failures (abort, a rank that returns early or panics,
//! calls the ranks disagree on) ending every rank with the right error and no hang.

use meniscus::comm::{selfcheck, Comm, CommError, Local, Single};
use meniscus::HostError;
use std::sync::atomic::{AtomicUsize, Ordering};

#[test]
fn self_check_passes_on_1_to_4_ranks() {
    for n in 1..=4 {
        for seed in [1, 7, 12345] {
            let out = Local::run(n, |c| selfcheck::run(c, seed, 10_000));
            for (r, o) in out.iter().enumerate() {
                let s = o
                    .as_ref()
                    .unwrap_or_else(|e| panic!("{n} ranks, seed {seed}: {e}"));
                assert!(s.checks > 50, "rank {r}: only {} checks", s.checks);
                assert_eq!(
                    s.bytes_sent == 0,
                    n == 1,
                    "rank {r} of {n} sent {}",
                    s.bytes_sent
                );
            }
        }
    }
}

#[test]
fn single_passes_the_self_check_and_sends_nothing() {
    let mut c = Single::new();
    let s = selfcheck::run(&mut c, 3, 1000).unwrap();
    assert!(s.checks > 50);
    assert_eq!(c.bytes_sent(), 0);
    assert_eq!((c.rank(), c.size()), (0, 1));
}

#[test]
fn exchange_delivers_each_slot_to_its_rank() {
    // Each slot names its source and destination, so a misdelivery cannot pass.
    for n in 1..=4 {
        let out = Local::run(n, |c| {
            let me = c.rank();
            let outgoing = (0..n)
                .map(|d| [me as u8, d as u8, 0xAB].repeat(d + me))
                .collect();
            (c.exchange(outgoing).unwrap(), c.bytes_sent())
        });
        for (me, (incoming, sent)) in out.iter().enumerate() {
            for (src, slot) in incoming.iter().enumerate() {
                assert_eq!(*slot, [src as u8, me as u8, 0xAB].repeat(me + src));
            }
            let want: usize = (0..n).filter(|&d| d != me).map(|d| 3 * (d + me)).sum();
            assert_eq!(*sent, want as u64, "rank {me} of {n}");
        }
    }
}

#[test]
fn sums_are_rank_order_folds_bit_for_bit() {
    // 1e16 + 1 - 1e16 + 1 is 1 in rank order, 0 in reverse order; -0.0 alone stays -0.0.
    let v = [1e16, 1.0, -1e16, 1.0];
    let reverse = ((v[3] + v[2]) + v[1]) + v[0];
    assert_ne!(reverse, 1.0, "the test values must be order-sensitive");
    let out = Local::run(4, |c| {
        let mut x = [v[c.rank()], -0.0, 0.1 * (c.rank() + 1) as f64];
        c.sum_f64(&mut x).unwrap();
        x
    });
    let p = |k: f64| 0.1 * k;
    let third = ((p(1.0) + p(2.0)) + p(3.0)) + p(4.0);
    for x in &out {
        assert_eq!(x[0], 1.0);
        assert!(x[1] == 0.0 && x[1].is_sign_negative());
        assert_eq!(x[2].to_bits(), third.to_bits());
        assert_eq!(x.map(f64::to_bits), out[0].map(f64::to_bits));
    }
    let one = Local::run(1, |c| {
        let mut x = [-0.0];
        c.sum_f64(&mut x).map(|_| x[0])
    });
    assert!(one[0].as_ref().unwrap().is_sign_negative());
    let mut x = [-0.0];
    Single::new().sum_f64(&mut x).unwrap();
    assert!(x[0].is_sign_negative());
}

#[test]
fn max_keeps_nan_and_u64_sum_reports_overflow() {
    let out = Local::run(3, |c| {
        let r = c.rank() as f64;
        let mut m = [r, -r, if c.rank() == 1 { f64::NAN } else { r }];
        c.max_f64(&mut m).unwrap();
        let mut u = [c.rank() as u64 + 1, u64::MAX / 2];
        let over = c.sum_u64(&mut u);
        (m, u, over)
    });
    for (m, _, over) in &out {
        assert_eq!(m[..2], [2.0, 0.0]);
        assert!(m[2].is_nan());
        assert_eq!(*over, Err(CommError::Overflow { index: 1 }));
    }
    let out = Local::run(3, |c| {
        let mut u = [c.rank() as u64 + 1, 1 << 40];
        c.sum_u64(&mut u).map(|_| u)
    });
    for u in out {
        assert_eq!(u.unwrap(), [6, 3 << 40]);
    }
}

#[test]
fn broadcast_and_all_gather_and_barrier() {
    let arrived = AtomicUsize::new(0);
    let out = Local::run(4, |c| {
        let me = c.rank();
        let gathered = c.all_gather(&vec![me as u8; me]).unwrap();
        let mut b = if me == 2 {
            b"from two".to_vec()
        } else {
            vec![9; 100]
        };
        c.broadcast(2, &mut b).unwrap();
        arrived.fetch_add(1, Ordering::SeqCst);
        c.barrier().unwrap();
        // Every rank passed the increment before any left the barrier.
        (gathered, b, arrived.load(Ordering::SeqCst), c.bytes_sent())
    });
    for (me, (gathered, b, seen, sent)) in out.into_iter().enumerate() {
        assert_eq!(
            gathered,
            (0..4).map(|r| vec![r as u8; r]).collect::<Vec<_>>()
        );
        assert_eq!(b, b"from two");
        assert_eq!(seen, 4);
        assert_eq!(sent, 3 * me as u64 + if me == 2 { 3 * 8 } else { 0 });
    }
}

#[test]
fn results_do_not_depend_on_thread_timing() {
    // Ranks reach each call in different orders (rank-dependent spinning); the bits agree.
    let run = |jitter: u64| {
        Local::run(4, |c| {
            let me = c.rank() as u64;
            let mut acc = Vec::new();
            for step in 0..20u64 {
                for _ in 0..((me * 7 + step * jitter) % 5) * 1000 {
                    std::thread::yield_now();
                }
                let mut v = [
                    (me + 1) as f64 * 0.1 + step as f64 * 1e-3,
                    1.0 / (me + step + 1) as f64,
                ];
                c.sum_f64(&mut v).unwrap();
                let got = c
                    .exchange(
                        (0..4)
                            .map(|d| vec![d as u8; (me + step) as usize % 3])
                            .collect(),
                    )
                    .unwrap();
                acc.push((v.map(f64::to_bits), got));
            }
            acc
        })
    };
    let first = run(0);
    for jitter in 1..4 {
        assert_eq!(run(jitter), first);
    }
}

/// Ranks 0..n: `bad` fails in `how` before call 2; the others make calls 0..5. `late`
/// delays the bad rank (so the others are already waiting in call 2 when it fails) or, if
/// false, the others (so it fails before they arrive): both orders must end the same way.
fn failing_run(
    n: usize,
    bad: usize,
    how: &str,
    late: bool,
) -> Vec<std::thread::Result<Result<(), CommError>>> {
    let pause = || std::thread::sleep(std::time::Duration::from_millis(20));
    Local::try_run(n, |c| {
        for call in 0..5 {
            if call == 2 && (c.rank() == bad) == late {
                pause();
            }
            if c.rank() == bad && call == 2 {
                match how {
                    "abort" => return Err(c.abort("the density blew up")),
                    "return" => return Ok(()),
                    _ => panic!("rank {bad} panics on purpose"),
                }
            }
            // Alternate the kinds of call, so pending calls of each kind are failed.
            if call % 2 == 0 {
                c.barrier()?;
            } else {
                let mut v = [1.0];
                c.sum_f64(&mut v)?;
            }
        }
        Ok(())
    })
}

#[test]
fn an_abort_ends_every_rank_with_its_message() {
    for n in 2..=4 {
        for bad in 0..n {
            for late in [true, false] {
                let out = failing_run(n, bad, "abort", late);
                for (r, o) in out.into_iter().enumerate() {
                    let e = o
                        .expect("no rank panicked")
                        .expect_err("every rank ends with the abort");
                    assert_eq!(
                        e,
                        CommError::Aborted {
                            rank: bad,
                            message: "the density blew up".into()
                        },
                        "rank {r} of {n}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_rank_that_returns_early_gives_peer_gone() {
    for n in 2..=4 {
        for bad in 0..n {
            for late in [true, false] {
                let out = failing_run(n, bad, "return", late);
                for (r, o) in out.into_iter().enumerate() {
                    let o = o.expect("no rank panicked");
                    let want = if r == bad {
                        Ok(())
                    } else {
                        Err(CommError::PeerGone {
                            rank: bad,
                            panicked: false,
                        })
                    };
                    assert_eq!(o, want, "rank {r} of {n}");
                }
            }
        }
    }
}

#[test]
fn a_rank_that_panics_gives_peer_gone_and_run_resumes_the_panic() {
    for (n, late) in [(2, true), (3, false), (4, true), (4, false)] {
        let bad = n - 1;
        let out = failing_run(n, bad, "panic", late);
        for (r, o) in out.into_iter().enumerate() {
            if r == bad {
                let payload = o.expect_err("the bad rank panicked");
                let msg = payload
                    .downcast_ref::<String>()
                    .cloned()
                    .unwrap_or_default();
                assert_eq!(msg, format!("rank {bad} panics on purpose"));
            } else {
                let e = o
                    .expect("only the bad rank panics")
                    .expect_err("the others fail");
                assert_eq!(
                    e,
                    CommError::PeerGone {
                        rank: bad,
                        panicked: true
                    }
                );
                assert!(e.to_string().contains("panicked"), "{e}");
            }
        }
    }
    // `run` waits for every rank, then resumes the panic.
    let finished = AtomicUsize::new(0);
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        Local::run(3, |c| {
            if c.rank() == 0 {
                panic!("rank 0 panics on purpose");
            }
            let r = c.barrier();
            finished.fetch_add(1, Ordering::SeqCst);
            r
        })
    }));
    assert!(caught.is_err());
    assert_eq!(finished.load(Ordering::SeqCst), 2);
}

#[test]
fn after_a_failure_every_later_call_fails_at_once() {
    let out = Local::run(3, |c| {
        if c.rank() == 1 {
            let _ = c.abort("stop");
        } else {
            assert!(c.barrier().is_err());
        }
        let mut v = [0u64];
        [
            c.barrier().err(),
            c.sum_u64(&mut v).err(),
            c.all_gather(b"x").err(),
            c.broadcast(0, &mut Vec::new()).err(),
            c.exchange(vec![Vec::new(); 3]).err(),
        ]
    });
    let want = Some(CommError::Aborted {
        rank: 1,
        message: "stop".into(),
    });
    for later in out {
        for e in later {
            assert_eq!(e, want);
        }
    }
}

#[test]
fn calls_the_ranks_disagree_on_give_mismatch_on_every_rank() {
    let out = Local::run(3, |c| {
        let mut v = vec![1.0; 2 + c.rank()];
        c.sum_f64(&mut v).unwrap_err()
    });
    for e in &out {
        let CommError::Mismatch { message } = e else {
            panic!("{e:?}")
        };
        assert!(message.contains("rank 2: sum_f64 of 4 values"), "{message}");
    }
    let out = Local::run(2, |c| {
        if c.rank() == 0 {
            c.barrier()
        } else {
            c.all_gather(b"").map(|_| ())
        }
    });
    for e in out {
        assert!(matches!(e, Err(CommError::Mismatch { .. })), "{e:?}");
    }
    let out = Local::run(2, |c| c.broadcast(c.rank(), &mut vec![1]).unwrap_err());
    assert!(matches!(out[0], CommError::Mismatch { .. }), "{:?}", out[0]);
}

#[test]
fn breaking_the_contract_aborts_with_a_clear_message() {
    let out = Local::run(3, |c| {
        let slots = if c.rank() == 2 { 2 } else { 3 };
        c.exchange(vec![Vec::new(); slots]).unwrap_err()
    });
    let want = CommError::Aborted {
        rank: 2,
        message: "rank 2: exchange got 2 outgoing slots for 3 ranks (a bug in the caller of comm)"
            .into(),
    };
    assert_eq!(out, vec![want.clone(), want.clone(), want]);
    let e = Local::run(2, |c| c.broadcast(5, &mut Vec::new()).unwrap_err());
    assert!(
        matches!(&e[0], CommError::Aborted { message, .. } if message.contains("root 5 of 2 ranks")),
        "{e:?}"
    );
    let mut s = Single::new();
    assert!(matches!(s.exchange(vec![]), Err(CommError::Aborted { .. })));
}

#[test]
fn comm_errors_become_host_errors_with_the_message() {
    let e: HostError = CommError::Aborted {
        rank: 3,
        message: "density past the pole".into(),
    }
    .into();
    assert_eq!(
        e.to_string(),
        "between the ranks of the run: rank 3 aborted the run: density past the pole"
    );
    let e: HostError = CommError::PeerGone {
        rank: 1,
        panicked: false,
    }
    .into();
    assert!(e.to_string().contains("rank 1 ended before a call"), "{e}");
}

#[test]
fn a_group_of_zero_ranks_is_empty() {
    assert!(Local::group(0).is_empty());
    assert!(Local::run(0, |c| c.rank()).is_empty());
}

#[test]
fn a_group_s_ranks_can_live_on_plain_threads() {
    // `Local` is `Send + 'static`: the decomposition may put each rank on its own thread.
    let handles: Vec<_> = Local::group(3)
        .into_iter()
        .map(|mut c| {
            std::thread::spawn(move || {
                let mut v = [c.rank() as u64];
                c.sum_u64(&mut v).map(|_| v[0])
            })
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), Ok(3));
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

    /// Any matrix of slot lengths (empty slots included): each rank gets exactly what each
    /// rank sent it, and the counters add up to what left each rank.
    #[test]
    fn exchange_delivers_any_slot_sizes(
        n in 1usize..=4,
        lens in proptest::collection::vec(0usize..300, 16),
        salt in proptest::prelude::any::<u8>(),
    ) {
        let slot = |src: usize, dest: usize| -> Vec<u8> {
            (0..lens[src * 4 + dest]).map(|i| (i as u8) ^ salt ^ (16 * src + dest) as u8).collect()
        };
        let out = Local::run(n, |c| {
            let me = c.rank();
            let got = c.exchange((0..n).map(|d| slot(me, d)).collect());
            (got, c.bytes_sent())
        });
        for (me, (got, sent)) in out.into_iter().enumerate() {
            let got = got.unwrap();
            for (src, s) in got.iter().enumerate() {
                proptest::prop_assert_eq!(s, &slot(src, me), "rank {} from {}", me, src);
            }
            let want: usize = (0..n).filter(|&d| d != me).map(|d| lens[me * 4 + d]).sum();
            proptest::prop_assert_eq!(sent, want as u64);
        }
    }
}
