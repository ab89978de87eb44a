// Criterion bench (reserved for its issue).
fn main() {}
