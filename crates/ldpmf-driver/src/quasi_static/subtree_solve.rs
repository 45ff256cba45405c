//! The preconditioner's triangular solves z = (L Lᵀ)⁻¹ r by independent subtrees of the
//! supernodal elimination tree, several at a time on the rayon pool
//! (docs/design/quasi-static.md, "Triangular solves by subtrees").
//!
//! One solve reads the whole factor twice (forward and backward) and is bound by the memory
//! bandwidth of one core (about 11 GB/s here, docs/performance.md); two cores read twice as
//! fast. Supernodes of different subtrees of the elimination tree do not depend on each
//! other, so the tree is cut into [`MAX_TASKS`] groups of whole subtrees (the tasks) and the
//! supernodes above them (the top). Forward: the tasks in parallel, each adding its updates of
//! the top unknowns into its own buffer; the buffers subtracted in task order; then the top,
//! supernode after supernode, each wide one in column blocks whose rectangular updates run in
//! row chunks on the pool. Backward: the top (its blocks' column dot products on the pool),
//! then the tasks in parallel (they only read the top). The tasks depend on the factor's
//! structure only, never on the thread count, and every sum runs in a fixed order: the same
//! bits with any number of threads (and with or without the AVX2 build of the kernels).
//!
//! The unknowns are relabelled so that every task's columns, then the top's, are contiguous
//! (a task owns a slice of the solution); the fill-reducing permutation is folded into the
//! copies in and out of that layout. The factor's values are faer's, read in place (a
//! supernode is a dense column-major block: its diagonal block on top of the rows below).

use std::ops::{Add, AddAssign, Div, Mul, Sub, SubAssign};

use ldpmf_assembly::faer::sparse::linalg::cholesky::SymbolicCholesky;
use ldpmf_assembly::faer::sparse::linalg::cholesky::SymbolicCholeskyRaw;
use rayon::prelude::*;

/// Groups of subtrees solved side by side. A constant, not the thread count, so that the
/// arithmetic is the same with any number of threads. Two fit the 2-core workstation: with 4,
/// 8 or 16 the top (of 18.6 % of the cross-code TPB factor's entries with 2) grows and the
/// measured solves were slower (docs/performance.md, "Triangular solves by subtrees"). The
/// top's wide supernodes also run in row chunks on the pool, on any number of threads.
pub const MAX_TASKS: usize = 2;

/// Arithmetic of the factor's values (f32 or f64).
pub trait Real:
    Copy
    + Default
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + AddAssign
    + SubAssign
{
    /// The value of an f64 in this arithmetic (rounded).
    fn of(v: f64) -> Self;
    /// This value as an f64.
    fn to_f64(self) -> f64;
}

impl Real for f32 {
    fn of(v: f64) -> Self {
        v as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Real for f64 {
    fn of(v: f64) -> Self {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// One supernode in the relabelled layout.
#[derive(Debug, Clone)]
struct Supernode {
    /// First column (relabelled; its columns are contiguous).
    col: usize,
    /// Number of columns.
    width: usize,
    /// Offset of its block in faer's values.
    val: usize,
    /// Its rows below the diagonal block: `rows[row..row + below]` (relabelled).
    row: usize,
    below: usize,
}

/// A group of whole subtrees: its supernodes in elimination order and its columns.
#[derive(Debug, Clone)]
struct Task {
    supernodes: Vec<usize>,
    /// Columns `[start, end)` of the relabelled layout.
    start: usize,
    end: usize,
    /// Longest below-diagonal part of its supernodes.
    max_below: usize,
}

/// The schedule of the subtree solves of one symbolic factor.
#[derive(Debug, Clone)]
pub struct SubtreeSolve {
    supernodes: Vec<Supernode>,
    rows: Vec<usize>,
    tasks: Vec<Task>,
    /// Supernodes of the top, in elimination order.
    top: Vec<usize>,
    /// First column of the top (all later columns are the top's).
    top_start: usize,
    top_max_below: usize,
    /// `source[k]`: the unknown of the caller's vector at relabelled position k.
    source: Vec<usize>,
    /// Share of the factor's entries in the tasks.
    task_share: f64,
    /// Run the AVX2 build of the kernels (present only where the CPU has it).
    avx: Option<Avx2>,
    /// Rectangles of the top's column blocks large enough to run on the pool.
    parallel_rectangles: usize,
}

/// Buffers of the solves in one arithmetic (allocated once per symbolic factor).
#[derive(Debug, Clone, Default)]
pub struct Workspace<T> {
    x: Vec<T>,
    tasks: Vec<TaskBuffers<T>>,
    top_tmp: Vec<T>,
}

/// One task's buffers: its updates of the top's unknowns (forward) and its gather/scatter
/// buffer.
#[derive(Debug, Clone, Default)]
struct TaskBuffers<T> {
    top_updates: Vec<T>,
    tmp: Vec<T>,
}

impl SubtreeSolve {
    /// The schedule of a supernodal factor. None (the caller uses faer's solve) for a
    /// simplicial factor, one without supernodes, or one whose supernodes are not in
    /// elimination order (a parent before its child; not seen with faer's analyses).
    pub fn new(symbolic: &SymbolicCholesky<usize>) -> Option<Self> {
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else {
            return None;
        };
        let n = sn.nrows();
        let count = sn.n_supernodes();
        if count == 0 {
            return None;
        }
        let begin = sn.supernode_begin();
        let end = sn.supernode_end();
        let val_ptr = sn.col_ptr_for_val();
        // Supernode of every column, parent of every supernode, work (entries) per subtree.
        let mut owner = vec![0usize; n];
        for s in 0..count {
            owner[begin[s]..end[s]].fill(s);
        }
        let mut parent = vec![usize::MAX; count];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); count];
        let mut work = vec![0usize; count];
        for s in 0..count {
            work[s] += val_ptr[s + 1] - val_ptr[s];
            if let Some(&first) = sn.supernode(s).pattern().first() {
                let p = owner[first];
                parent[s] = p;
                children[p].push(s);
            }
        }
        // Children precede their parents (faer's supernodes are in elimination order).
        if (0..count).any(|s| parent[s] != usize::MAX && parent[s] <= s) {
            return None;
        }
        let mut subtree = work.clone();
        for s in 0..count {
            if parent[s] != usize::MAX {
                subtree[parent[s]] += subtree[s];
            }
        }
        let total: usize = work.iter().sum();
        // Split the heaviest subtree (its root goes to the top) while there are fewer than
        // MAX_TASKS subtrees and the heaviest holds more than a 1/(2 MAX_TASKS) share.
        let mut candidates: Vec<usize> = (0..count).filter(|&s| parent[s] == usize::MAX).collect();
        let mut is_top = vec![false; count];
        while let Some((k, &heaviest)) = candidates
            .iter()
            .enumerate()
            .max_by_key(|&(k, &s)| (subtree[s], std::cmp::Reverse(k)))
        {
            if candidates.len() >= MAX_TASKS
                || children[heaviest].is_empty()
                || subtree[heaviest] * 2 * MAX_TASKS <= total
            {
                break;
            }
            candidates.swap_remove(k);
            is_top[heaviest] = true;
            candidates.extend(children[heaviest].iter().copied());
            candidates.sort_unstable();
        }
        // Group the subtrees into at most MAX_TASKS tasks: heaviest first, each to the lightest
        // group (ties: the lower group).
        let groups = candidates.len().min(MAX_TASKS);
        let mut order = candidates.clone();
        order.sort_by_key(|&s| (std::cmp::Reverse(subtree[s]), s));
        let mut group_of_root = vec![usize::MAX; count];
        let mut load = vec![0usize; groups];
        for &s in &order {
            let g = (0..groups).min_by_key(|&g| (load[g], g)).unwrap_or(0);
            load[g] += subtree[s];
            group_of_root[s] = g;
        }
        // Task of every supernode (a root's group, inherited down the tree: descend from the
        // top, parents before children, i.e. in reverse elimination order).
        let mut group = vec![usize::MAX; count];
        for s in (0..count).rev() {
            if is_top[s] {
                continue;
            }
            group[s] = if group_of_root[s] != usize::MAX {
                group_of_root[s]
            } else {
                group[parent[s]]
            };
        }
        // Relabelled layout: the tasks' supernodes (in elimination order), then the top's.
        let mut task_supernodes: Vec<Vec<usize>> = vec![Vec::new(); groups];
        let mut top = Vec::new();
        for s in 0..count {
            if is_top[s] {
                top.push(s);
            } else {
                task_supernodes[group[s]].push(s);
            }
        }
        let mut new_col = vec![0usize; n];
        let mut next = 0usize;
        let mut supernodes = vec![
            Supernode {
                col: 0,
                width: 0,
                val: 0,
                row: 0,
                below: 0
            };
            count
        ];
        let mut tasks = Vec::with_capacity(groups);
        let mut place = |s: usize, next: &mut usize| {
            for (k, c) in (begin[s]..end[s]).enumerate() {
                new_col[c] = *next + k;
            }
            supernodes[s].col = *next;
            supernodes[s].width = end[s] - begin[s];
            supernodes[s].val = val_ptr[s];
            *next += end[s] - begin[s];
        };
        for list in task_supernodes {
            let start = next;
            for &s in &list {
                place(s, &mut next);
            }
            tasks.push(Task {
                supernodes: list,
                start,
                end: next,
                max_below: 0,
            });
        }
        let top_start = next;
        for &s in &top {
            place(s, &mut next);
        }
        let mut rows = Vec::with_capacity(sn.row_idx().len());
        for (s, node) in supernodes.iter_mut().enumerate() {
            let pattern = sn.supernode(s).pattern();
            node.row = rows.len();
            node.below = pattern.len();
            rows.extend(pattern.iter().map(|&r| new_col[r]));
        }
        for task in &mut tasks {
            task.max_below = task
                .supernodes
                .iter()
                .map(|&s| supernodes[s].below)
                .max()
                .unwrap_or(0);
        }
        let top_max_below = top.iter().map(|&s| supernodes[s].below).max().unwrap_or(0);
        let fwd: Vec<usize> = match symbolic.perm() {
            Some(p) => p.arrays().0.to_vec(),
            None => (0..n).collect(),
        };
        let mut source = vec![0usize; n];
        for (old, &f) in fwd.iter().enumerate() {
            source[new_col[old]] = f;
        }
        let task_work: usize = (0..count).filter(|&s| !is_top[s]).map(|s| work[s]).sum();
        let parallel_rectangles = top
            .iter()
            .map(|&s| {
                let (w, rows) = (
                    end[s] - begin[s],
                    end[s] - begin[s] + sn.supernode(s).pattern().len(),
                );
                (0..w)
                    .step_by(WIDE_BLOCK)
                    .filter(|&jb| {
                        let je = (jb + WIDE_BLOCK).min(w);
                        rectangle_on_pool(rows, jb, je)
                    })
                    .count()
            })
            .sum();
        Some(Self {
            supernodes,
            rows,
            tasks,
            top,
            top_start,
            top_max_below,
            source,
            task_share: task_work as f64 / total.max(1) as f64,
            avx: Avx2::detect(),
            parallel_rectangles,
        })
    }

    /// Number of tasks (at most [`MAX_TASKS`]).
    pub fn task_count(&self) -> usize {
        self.tasks.len()
    }

    /// The same schedule with the baseline-CPU build of the kernels (the same bits as the
    /// AVX2 build; tests/subtree_solve.rs).
    pub fn with_baseline_kernels(mut self) -> Self {
        self.avx = None;
        self
    }

    /// Column blocks of the top whose rectangles run on the pool (forward and backward each).
    pub fn parallel_rectangles(&self) -> usize {
        self.parallel_rectangles
    }

    /// Share of the factor's entries in the tasks (the rest is the top's).
    pub fn task_share(&self) -> f64 {
        self.task_share
    }

    /// Buffers for solves in the arithmetic T.
    pub fn workspace<T: Real>(&self) -> Workspace<T> {
        let n_top = self.source.len() - self.top_start;
        Workspace {
            x: vec![T::default(); self.source.len()],
            tasks: self
                .tasks
                .iter()
                .map(|t| TaskBuffers {
                    top_updates: vec![T::default(); n_top],
                    tmp: vec![T::default(); t.max_below],
                })
                .collect(),
            top_tmp: vec![T::default(); self.top_max_below],
        }
    }

    /// z = (L Lᵀ)⁻¹ r with faer's factor `values` (of the symbolic factor this was built from).
    pub fn solve<T: Real>(&self, values: &[T], ws: &mut Workspace<T>, r: &[f64], z: &mut [f64]) {
        let n = self.source.len();
        assert!(
            r.len() == n && z.len() == n && ws.x.len() == n && ws.tasks.len() == self.tasks.len(),
            "subtree solve: vectors of {}/{} and a workspace of {}/{} tasks for {n} unknowns and {} tasks (a workspace of another factor?)",
            r.len(),
            z.len(),
            ws.x.len(),
            ws.tasks.len(),
            self.tasks.len()
        );
        let Workspace {
            x,
            tasks: buffers,
            top_tmp,
        } = ws;
        for (xk, &src) in x.iter_mut().zip(&self.source) {
            *xk = T::of(r[src]);
        }
        let (task_part, top_x) = x.split_at_mut(self.top_start);
        // Forward: the tasks side by side, then their top updates in task order, then the top.
        for_each_task(task_part, &self.tasks, buffers, &|task, local, buf| {
            let TaskBuffers { top_updates, tmp } = buf;
            top_updates.fill(T::default());
            for &s in &task.supernodes {
                let node = &self.supernodes[s];
                let below = &self.rows[node.row..node.row + node.below];
                let tmp = &mut tmp[..node.below];
                let c = node.col - task.start;
                forward_supernode(
                    self.avx,
                    self.block(values, node),
                    &mut local[c..c + node.width],
                    tmp,
                );
                for (&row, &t) in below.iter().zip(tmp.iter()) {
                    if row < task.end {
                        local[row - task.start] -= t;
                    } else {
                        top_updates[row - self.top_start] += t;
                    }
                }
            }
        });
        for buf in buffers.iter() {
            for (xk, &u) in top_x.iter_mut().zip(&buf.top_updates) {
                *xk -= u;
            }
        }
        for &s in &self.top {
            let node = &self.supernodes[s];
            let below = &self.rows[node.row..node.row + node.below];
            let tmp = &mut top_tmp[..node.below];
            let c = node.col - self.top_start;
            forward_wide(
                self.avx,
                self.block(values, node),
                &mut top_x[c..c + node.width],
                tmp,
            );
            for (&row, &t) in below.iter().zip(tmp.iter()) {
                top_x[row - self.top_start] -= t;
            }
        }
        // Backward: the top, then the tasks side by side (reading the top).
        for &s in self.top.iter().rev() {
            let node = &self.supernodes[s];
            let below = &self.rows[node.row..node.row + node.below];
            let tmp = &mut top_tmp[..node.below];
            for (t, &row) in tmp.iter_mut().zip(below) {
                *t = top_x[row - self.top_start];
            }
            let c = node.col - self.top_start;
            backward_wide(
                self.avx,
                self.block(values, node),
                &mut top_x[c..c + node.width],
                tmp,
            );
        }
        let top_x: &[T] = top_x;
        for_each_task(task_part, &self.tasks, buffers, &|task, local, buf| {
            for &s in task.supernodes.iter().rev() {
                let node = &self.supernodes[s];
                let below = &self.rows[node.row..node.row + node.below];
                let tmp = &mut buf.tmp[..node.below];
                for (t, &row) in tmp.iter_mut().zip(below) {
                    *t = if row < task.end {
                        local[row - task.start]
                    } else {
                        top_x[row - self.top_start]
                    };
                }
                let c = node.col - task.start;
                backward_supernode(
                    self.avx,
                    self.block(values, node),
                    &mut local[c..c + node.width],
                    tmp,
                );
            }
        });
        for (xk, &src) in x.iter().zip(&self.source) {
            z[src] = xk.to_f64();
        }
    }

    /// The dense block of a supernode: (width + below) rows × width columns, column-major.
    fn block<'v, T>(&self, values: &'v [T], node: &Supernode) -> Block<'v, T> {
        let rows = node.width + node.below;
        Block {
            values: &values[node.val..node.val + rows * node.width],
            rows,
            width: node.width,
        }
    }
}

/// Proof that the CPU runs AVX and AVX2: only [`Avx2::detect`] makes one, so a kernel given
/// one may run its `#[target_feature]` build.
#[derive(Debug, Clone, Copy)]
struct Avx2(());

impl Avx2 {
    /// Some where the CPU reports AVX and AVX2.
    fn detect() -> Option<Self> {
        #[cfg(target_arch = "x86_64")]
        {
            (std::arch::is_x86_feature_detected!("avx")
                && std::arch::is_x86_feature_detected!("avx2"))
            .then_some(Self(()))
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            None
        }
    }
}

/// `f(task, its slice of the relabelled solution, its buffers)` for every task, side by side on
/// the rayon pool (tasks are contiguous and in order: the slices are split off one by one).
fn for_each_task<T, F>(x: &mut [T], tasks: &[Task], buffers: &mut [TaskBuffers<T>], f: &F)
where
    T: Send,
    F: Fn(&Task, &mut [T], &mut TaskBuffers<T>) + Sync,
{
    let (Some((task, rest)), Some((buf, rest_buffers))) =
        (tasks.split_first(), buffers.split_first_mut())
    else {
        return;
    };
    let (local, tail) = x.split_at_mut(task.end - task.start);
    if rest.is_empty() {
        f(task, local, buf);
    } else {
        rayon::join(
            || f(task, local, buf),
            || for_each_task(tail, rest, rest_buffers, f),
        );
    }
}

/// A supernode's dense block.
struct Block<'v, T> {
    values: &'v [T],
    rows: usize,
    width: usize,
}

/// Kernels compiled twice: for the baseline CPU and with AVX2 (256-bit lanes), chosen at run
/// time ([`SubtreeSolve::new`]). Neither contracts a·b + c into a fused multiply-add and both
/// sum in the same order, so both give the same bits (tested).
macro_rules! dispatch {
    ($(#[$doc:meta])* fn $name:ident / $avx:ident = $imp:ident ($($arg:ident: $ty:ty),*) $(-> $ret:ty)?) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx,avx2")]
        fn $avx<T: Real>($($arg: $ty),*) $(-> $ret)? {
            $imp($($arg),*)
        }
        $(#[$doc])*
        #[inline]
        fn $name<T: Real>(avx: Option<Avx2>, $($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            if avx.is_some() {
                // SAFETY: an `Avx2` exists only where the CPU reports AVX and AVX2
                // (`Avx2::detect`).
                return unsafe { $avx($($arg),*) };
            }
            let _ = avx;
            $imp($($arg),*)
        }
    };
}

dispatch! {
    /// [`forward_supernode_impl`] for this CPU.
    fn forward_supernode / forward_supernode_avx = forward_supernode_impl(block: Block<'_, T>, x: &mut [T], tmp: &mut [T])
}
dispatch! {
    /// [`backward_supernode_impl`] for this CPU.
    fn backward_supernode / backward_supernode_avx = backward_supernode_impl(block: Block<'_, T>, x: &mut [T], g: &[T])
}
dispatch! {
    /// [`accumulate_columns_impl`] for this CPU.
    fn accumulate_columns / accumulate_columns_avx = accumulate_columns_impl(out: &mut [T], columns: (&[T], usize), row0: usize, jb: usize, xs: &[T], subtract: bool)
}
dispatch! {
    /// dot(a, b) + dot(c, d) for this CPU.
    fn dot_pair / dot_pair_avx = dot_pair_impl(a: &[T], b: &[T], c: &[T], d: &[T]) -> T
}

/// dot(a, b) + dot(c, d).
#[inline(always)]
fn dot_pair_impl<T: Real>(a: &[T], b: &[T], c: &[T], d: &[T]) -> T {
    dot(a, b) + dot(c, d)
}

/// Forward substitution through one supernode: x ← L_d⁻¹ x (L_d the diagonal block), then
/// tmp ← L_b x (L_b the rows below), four columns at a time (one pass over the block).
#[inline(always)]
fn forward_supernode_impl<T: Real>(block: Block<'_, T>, x: &mut [T], tmp: &mut [T]) {
    let (w, rows, v) = (block.width, block.rows, block.values);
    for j in 0..w {
        let col = &v[j * rows..j * rows + w];
        let xj = x[j] / col[j];
        x[j] = xj;
        for (xi, &l) in x[j + 1..].iter_mut().zip(&col[j + 1..]) {
            *xi -= l * xj;
        }
    }
    tmp.fill(T::default());
    let below = |j: usize| &v[j * rows + w..(j + 1) * rows];
    let mut j = 0;
    while j + 4 <= w {
        let (x0, x1, x2, x3) = (x[j], x[j + 1], x[j + 2], x[j + 3]);
        let columns = below(j)
            .iter()
            .zip(below(j + 1))
            .zip(below(j + 2))
            .zip(below(j + 3));
        for (t, (((&a, &b), &c), &d)) in tmp.iter_mut().zip(columns) {
            *t += (a * x0 + b * x1) + (c * x2 + d * x3);
        }
        j += 4;
    }
    for (k, &xk) in x.iter().enumerate().skip(j) {
        for (t, &a) in tmp.iter_mut().zip(below(k)) {
            *t += a * xk;
        }
    }
}

/// Backward substitution through one supernode: x ← L_d⁻ᵀ (x − L_bᵀ g), g the gathered
/// solution at its rows below (one pass over the block).
#[inline(always)]
fn backward_supernode_impl<T: Real>(block: Block<'_, T>, x: &mut [T], g: &[T]) {
    let (w, rows, v) = (block.width, block.rows, block.values);
    let below = |j: usize| &v[j * rows + w..(j + 1) * rows];
    for (j, xj) in x.iter_mut().enumerate() {
        *xj -= dot(below(j), g);
    }
    for j in (0..w).rev() {
        let col = &v[j * rows..j * rows + w];
        let acc = dot(&col[j + 1..], &x[j + 1..w]);
        x[j] = (x[j] - acc) / col[j];
    }
}

/// Column blocks of the top's supernodes (`forward_wide`, `backward_wide`).
const WIDE_BLOCK: usize = 64;
/// Rows per parallel chunk of a top supernode's rectangular updates.
const WIDE_CHUNK: usize = 256;
/// Entries of a rectangular update below which it runs on the calling thread (the arithmetic
/// is the same either way: a fixed order per row or column).
const WIDE_PARALLEL_ENTRIES: usize = 16_384;

/// The rectangle of the column block [jb, je) of a supernode block of `rows` rows (the rows
/// from je on) runs on the pool.
fn rectangle_on_pool(rows: usize, jb: usize, je: usize) -> bool {
    (rows - je) * (je - jb) >= WIDE_PARALLEL_ENTRIES
}

/// [`forward_supernode`] for the supernodes of the top (the wide ones: a narrow one is a
/// single block), in column blocks of [`WIDE_BLOCK`]: each block's triangle on the calling
/// thread, its rectangle below (the diagonal block's later rows and the rows below) in row
/// chunks on the rayon pool when it has [`WIDE_PARALLEL_ENTRIES`] or more.
fn forward_wide<T: Real>(avx: Option<Avx2>, block: Block<'_, T>, x: &mut [T], tmp: &mut [T]) {
    let (w, rows, v) = (block.width, block.rows, block.values);
    tmp.fill(T::default());
    let mut jb = 0;
    while jb < w {
        let je = (jb + WIDE_BLOCK).min(w);
        for j in jb..je {
            let col = &v[j * rows..j * rows + je];
            let xj = x[j] / col[j];
            x[j] = xj;
            for (xi, &l) in x[j + 1..je].iter_mut().zip(&col[j + 1..]) {
                *xi -= l * xj;
            }
        }
        let (head, tail) = x.split_at_mut(je);
        let xs = &head[jb..];
        let parallel = rectangle_on_pool(rows, jb, je);
        let rect = |out: &mut [T], row0: usize, subtract: bool| {
            accumulate_columns(avx, out, (v, rows), row0, jb, xs, subtract);
        };
        if parallel {
            rayon::join(
                || {
                    tail.par_chunks_mut(WIDE_CHUNK)
                        .enumerate()
                        .for_each(|(k, out)| rect(out, je + k * WIDE_CHUNK, true));
                },
                || {
                    tmp.par_chunks_mut(WIDE_CHUNK)
                        .enumerate()
                        .for_each(|(k, out)| rect(out, w + k * WIDE_CHUNK, false));
                },
            );
        } else {
            for (k, out) in tail.chunks_mut(WIDE_CHUNK).enumerate() {
                rect(out, je + k * WIDE_CHUNK, true);
            }
            for (k, out) in tmp.chunks_mut(WIDE_CHUNK).enumerate() {
                rect(out, w + k * WIDE_CHUNK, false);
            }
        }
        jb = je;
    }
}

/// out[i] ∓= Σ_j L[row0 + i, jb + j] xs[j] over the block's columns jb.. (`columns`: the
/// block's values and its rows per column), four columns at a time: out[i] ∓= (a x₀ + b x₁) +
/// (c x₂ + d x₃), groups in column order (a fixed order per row).
#[inline(always)]
fn accumulate_columns_impl<T: Real>(
    out: &mut [T],
    (v, rows): (&[T], usize),
    row0: usize,
    jb: usize,
    xs: &[T],
    subtract: bool,
) {
    let len = out.len();
    let col = |j: usize| &v[(jb + j) * rows + row0..(jb + j) * rows + row0 + len];
    let mut j = 0;
    while j + 4 <= xs.len() {
        let (x0, x1, x2, x3) = (xs[j], xs[j + 1], xs[j + 2], xs[j + 3]);
        let columns = col(j)
            .iter()
            .zip(col(j + 1))
            .zip(col(j + 2))
            .zip(col(j + 3));
        if subtract {
            for (t, (((&a, &b), &c), &d)) in out.iter_mut().zip(columns) {
                *t -= (a * x0 + b * x1) + (c * x2 + d * x3);
            }
        } else {
            for (t, (((&a, &b), &c), &d)) in out.iter_mut().zip(columns) {
                *t += (a * x0 + b * x1) + (c * x2 + d * x3);
            }
        }
        j += 4;
    }
    for (k, &xk) in xs.iter().enumerate().skip(j) {
        if subtract {
            for (t, &a) in out.iter_mut().zip(col(k)) {
                *t -= a * xk;
            }
        } else {
            for (t, &a) in out.iter_mut().zip(col(k)) {
                *t += a * xk;
            }
        }
    }
}

/// [`backward_supernode`] for the supernodes of the top, in column blocks of
/// [`WIDE_BLOCK`] from the last: each block's columns take their dot products with the solved
/// later rows and the rows below on the rayon pool, then its triangle on the calling thread.
fn backward_wide<T: Real>(avx: Option<Avx2>, block: Block<'_, T>, x: &mut [T], g: &[T]) {
    let (w, rows, v) = (block.width, block.rows, block.values);
    let mut je = w;
    while je > 0 {
        let jb = je.saturating_sub(WIDE_BLOCK);
        {
            let (head, later) = x.split_at_mut(je);
            let later: &[T] = later;
            let cols = &mut head[jb..];
            let dots = |(k, xj): (usize, &mut T)| {
                let j = jb + k;
                let col = &v[j * rows..(j + 1) * rows];
                *xj -= dot_pair(avx, &col[je..w], later, &col[w..], g);
            };
            if rectangle_on_pool(rows, jb, je) {
                cols.par_iter_mut()
                    .enumerate()
                    .with_min_len(4)
                    .for_each(dots);
            } else {
                cols.iter_mut().enumerate().for_each(dots);
            }
        }
        for j in (jb..je).rev() {
            let col = &v[j * rows..j * rows + je];
            let acc = dot_pair(avx, &col[j + 1..], &x[j + 1..je], &[], &[]);
            x[j] = (x[j] - acc) / col[j];
        }
        je = jb;
    }
}

/// Dot product with eight independent partial sums (vectorizable; a fixed order).
#[inline(always)]
fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    let mut acc = [T::default(); 8];
    let ca = a.chunks_exact(8);
    let cb = b.chunks_exact(8);
    let tail = ca.remainder().iter().zip(cb.remainder());
    for (x, y) in ca.zip(cb) {
        let (Ok(x), Ok(y)) = (<&[T; 8]>::try_from(x), <&[T; 8]>::try_from(y)) else {
            continue;
        };
        for ((a, &x), &y) in acc.iter_mut().zip(x).zip(y) {
            *a += x * y;
        }
    }
    let mut s = lanes_sum(&acc);
    for (x, y) in tail {
        s += *x * *y;
    }
    s
}

/// Sum of eight partial sums in a fixed pairing.
#[inline(always)]
fn lanes_sum<T: Real>(acc: &[T; 8]) -> T {
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))
}
