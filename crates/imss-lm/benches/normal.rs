//! The crossover of the normal equations' backends (`imss_lm::normal::FAER_FROM`): `$J^\top J$`
//! of an `m × n` Jacobian with ten residuals per unknown, by nalgebra and by faer.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use imss_lm::nalgebra::DMatrix;
use imss_lm::normal::{Backend, gram};

fn products(c: &mut Criterion) {
    let mut group = c.benchmark_group("gram");
    for n in [4, 8, 12, 16, 24, 32, 64, 128, 256] {
        let j = DMatrix::from_fn(10 * n, n, |i, k| ((i * 31 + k * 7) as f64 * 0.37).sin());
        for (name, backend) in [("nalgebra", Backend::Nalgebra), ("faer", Backend::Faer)] {
            group.bench_with_input(BenchmarkId::new(name, n), &j, |b, j| b.iter(|| gram(j, backend)));
        }
    }
    group.finish();
}

criterion_group!(benches, products);
criterion_main!(benches);
