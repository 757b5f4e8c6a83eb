mod figures;
mod report;

fn main() {}
