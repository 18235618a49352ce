//! The huge-page allocator keeps every byte it is given, through growth
//! and shrinking, and on a Linux kernel whose transparent huge pages are in
//! `madvise` or `always` mode a large table it allocates is in fact backed
//! by huge pages once touched (read back from `/proc/self/smaps`).

use polyomino::HugePages;
use polyomino::huge_pages::HUGE_PAGE;

#[global_allocator]
static ALLOCATOR: HugePages = HugePages;

/// Every path of `realloc`: small to small, small to large, large to
/// large within the same huge pages and past them, large to small; and a
/// large zeroed allocation is zeroed.
#[test]
fn contents_survive_growth_and_shrinking() {
    let check = |t: &Vec<u64>| assert!(t.iter().enumerate().all(|(i, &v)| v == i as u64));
    let mut table: Vec<u64> = (0..1000).collect();
    table.reserve_exact(2000); // small to small
    check(&table);
    table.reserve_exact(3 * HUGE_PAGE / 8); // small to large
    table.extend(1000..(3 * HUGE_PAGE / 8) as u64);
    check(&table);
    let at = table.as_ptr();
    table.reserve_exact(HUGE_PAGE / 16); // 3 MiB to 3.5 MiB: the same 4 MiB mapping
    assert_eq!(table.as_ptr(), at, "grown in place within its huge pages");
    table.reserve_exact(5 * HUGE_PAGE / 8); // past them
    table.extend((3 * HUGE_PAGE / 8) as u64..(8 * HUGE_PAGE / 8) as u64);
    check(&table);
    assert_eq!(table.len(), HUGE_PAGE);
    table.truncate(1000);
    table.shrink_to_fit(); // large to small
    check(&table);
    let zeroed = vec![0u32; 5 * HUGE_PAGE / 4];
    assert!(zeroed.iter().all(|&v| v == 0));
    // An alignment past a huge page goes to the system allocator.
    let layout = std::alloc::Layout::from_size_align(3 * HUGE_PAGE, 2 * HUGE_PAGE).unwrap();
    // SAFETY: a non-zero layout, freed below with the same layout.
    unsafe {
        let block = std::alloc::alloc(layout);
        assert!(!block.is_null());
        assert_eq!(block as usize % (2 * HUGE_PAGE), 0);
        block.write_bytes(7, layout.size());
        assert_eq!(*block.add(layout.size() - 1), 7);
        std::alloc::dealloc(block, layout);
    }
}

/// The transparent-huge-page mode, the bracketed word of the kernel's
/// setting, if the kernel has them.
#[cfg(target_os = "linux")]
fn thp_mode() -> Option<String> {
    let text = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled").ok()?;
    let start = text.find('[')? + 1;
    let end = start + text[start..].find(']')?;
    Some(text[start..end].to_string())
}

/// The `AnonHugePages` of the mapping holding `address`, in kB.
#[cfg(target_os = "linux")]
fn anon_huge_kb(address: usize) -> Option<u64> {
    let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
    let mut inside = false;
    for line in smaps.lines() {
        let first = line.split_whitespace().next().unwrap_or("");
        if let Some((lo, hi)) = first.split_once('-')
            && let (Ok(lo), Ok(hi)) = (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
        {
            inside = (lo..hi).contains(&address);
            continue;
        }
        if inside && let Some(rest) = line.strip_prefix("AnonHugePages:") {
            return rest.trim().trim_end_matches("kB").trim().parse().ok();
        }
    }
    None
}

#[cfg(target_os = "linux")]
#[test]
fn a_large_table_is_backed_by_huge_pages() {
    let Some(mode) = thp_mode() else {
        eprintln!("no transparent huge pages in this kernel: nothing to check");
        return;
    };
    if mode == "never" {
        eprintln!("transparent huge pages are off (`never`): nothing to check");
        return;
    }
    // 64 MiB written page by page: 31 or 32 whole huge pages inside it.
    let mut table = vec![0u8; 32 * HUGE_PAGE];
    for k in (0..table.len()).step_by(4096) {
        table[k] = 1;
    }
    let middle = table.as_ptr() as usize + table.len() / 2;
    let huge = anon_huge_kb(middle).expect("the table's mapping is in /proc/self/smaps");
    eprintln!("mode `{mode}`: the 64 MiB table has {huge} kB on huge pages");
    assert!(
        huge >= 2048,
        "mode `{mode}`: the 64 MiB table has {huge} kB on huge pages"
    );
    assert_eq!(table.iter().map(|&b| u64::from(b)).sum::<u64>(), 16384);
}
