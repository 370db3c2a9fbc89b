use super::threads::ThreadRanks;
use super::*;

fn on_threads<T: Send + 'static>(
    size: usize,
    f: impl Fn(Ranks) -> T + Send + Sync + 'static,
) -> Vec<T> {
    let f = Arc::new(f);
    let handles: Vec<_> = ThreadRanks::set(size)
        .into_iter()
        .map(|r| {
            let f = f.clone();
            std::thread::spawn(move || f(r))
        })
        .collect();
    handles.into_iter().map(|h| h.join().unwrap()).collect()
}

#[test]
fn threads_deliver_each_parcel_to_its_rank_over_many_rounds() {
    let got = on_threads(3, |r| {
        let me = r.rank() as u8;
        (0..50u8)
            .map(|round| {
                let parcels: Vec<Vec<u8>> = (0..3u8).map(|to| vec![me, to, round]).collect();
                r.0.all_to_all(&parcels)
            })
            .collect::<Vec<_>>()
    });
    for (me, rounds) in got.iter().enumerate() {
        for (round, came) in rounds.iter().enumerate() {
            for (src, p) in came.iter().enumerate() {
                assert_eq!(p, &vec![src as u8, me as u8, round as u8]);
            }
        }
    }
}

#[test]
fn reductions_agree_on_every_rank() {
    let got = on_threads(4, |r| {
        let x = [3.0, -1.5, 7.25, 0.0][r.rank()];
        (
            r.min(x),
            r.max(x),
            r.total(r.rank() as u64 + 1),
            r.gather(&[r.rank() as u32; 2]),
        )
    });
    for g in got {
        assert_eq!((g.0, g.1, g.2), (-1.5, 7.25, 10));
        assert_eq!(g.3, vec![0, 0, 1, 1, 2, 2, 3, 3]);
    }
}

#[test]
fn the_meter_counts_each_call_and_the_bytes_sent_to_other_ranks() {
    let got = on_threads(3, |r| {
        let me = r.rank();
        // Rank r sends r + 1 + to bytes to rank `to`; its own parcel is not traffic.
        let parcels: Vec<Vec<u8>> = (0..3).map(|to| vec![0; me + 1 + to]).collect();
        r.0.all_to_all(&parcels);
        r.0.all_gather(&[1, 2, 3, 4]);
        r.traffic()
    });
    for (me, t) in got.iter().enumerate() {
        let to_others: usize = (0..3).filter(|&to| to != me).map(|to| me + 1 + to).sum();
        assert_eq!(t.calls, 2, "rank {me}");
        assert_eq!(t.bytes_sent, (to_others + 4 * 2) as u64, "rank {me}");
        assert!(t.seconds >= 0.0);
    }
}
