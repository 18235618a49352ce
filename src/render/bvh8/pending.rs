//! The traversals' stack of pending nodes: a fixed part in place, left
//! uninitialised, that spills to the heap, and the table by which the AVX2
//! traversals push a node's hit children in one permuted 8-lane store.

/// A stack of pending traversal entries (`T`: a node index, or a node
/// with its entry distance), `N` of them in place and the rest on the heap;
/// it starts empty. The in-place part is left uninitialised (zeroing it
/// would cost more than most traversals do): entries below `top` are
/// always written first, by [`Pending::push`] or by the traversals' 8-lane
/// pushes, which write there directly while 8 more fit.
pub(super) struct Pending<T, const N: usize> {
    pub(super) top: usize,
    pub(super) stack: [std::mem::MaybeUninit<T>; N],
    spill: Vec<T>,
}

/// A closest-hit traversal's pending node and its entry distance, in this
/// order in memory (its 8-lane push writes them so).
#[derive(Clone, Copy)]
#[repr(C)]
pub(super) struct PendingEntry {
    pub(super) node: u32,
    pub(super) entry: f32,
}

impl<T: Copy, const N: usize> Pending<T, N> {
    /// No entry: a traversal starts at the root without a trip through
    /// the stack.
    #[inline]
    pub(super) fn empty() -> Self {
        Self {
            top: 0,
            stack: [const { std::mem::MaybeUninit::uninit() }; N],
            spill: Vec::new(),
        }
    }

    #[inline]
    pub(super) fn push(&mut self, entry: T) {
        if self.top < N {
            self.stack[self.top].write(entry);
            self.top += 1;
        } else {
            self.spill.push(entry);
        }
    }

    /// The last entry pushed to the in-place part, else the heap's (the
    /// order the traversals' answers do not depend on; the heap is reached
    /// only past `N` pending nodes).
    #[inline]
    pub(super) fn pop(&mut self) -> Option<T> {
        if self.top > 0 {
            self.top -= 1;
            // SAFETY: every entry below `top` was written first.
            return Some(unsafe { self.stack[self.top].assume_init() });
        }
        self.spill.pop()
    }
}

/// For each 8-bit mask, the positions of its set bits in increasing order,
/// then zeros: the lane permutation that packs a vector's masked lanes to
/// its front, in order.
pub(super) static PACK: [[u32; 8]; 256] = {
    let mut table = [[0u32; 8]; 256];
    let mut mask = 0;
    while mask < 256 {
        let (mut bit, mut k) = (0, 0);
        while bit < 8 {
            if mask & (1 << bit) != 0 {
                table[mask][k] = bit as u32;
                k += 1;
            }
            bit += 1;
        }
        mask += 1;
    }
    table
};
