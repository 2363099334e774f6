#[test]
fn smoke() {
    let src = std::fs::read_to_string("../models/double_pendulum.yaml").unwrap();
    let mut m = match kanegen_derive::model::load(&src, "models/double_pendulum.yaml") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let eq = kanegen_derive::kane::derive(&mut m);
    let mut vals = m.default_symbol_values();
    vals[m.coords[0].q.index()] = 0.3;
    vals[m.coords[1].q.index()] = -0.7;
    vals[m.coords[0].u.index()] = 1.1;
    vals[m.coords[1].u.index()] = 0.4;
    for i in 0..2 {
        for j in 0..2 {
            println!("M{i}{j} = {} = {}", m.arena.display(eq.mass_matrix[i][j]), m.arena.eval(eq.mass_matrix[i][j], &vals));
        }
        println!("f{i} = {} = {}", m.arena.display(eq.forcing[i]), m.arena.eval(eq.forcing[i], &vals));
        let s = m.arena.simplified(eq.mass_matrix[i][i], 500);
        println!("simplified M{i}{i} = {}", m.arena.display(s));
    }
    println!("arena {}", m.arena.len());
}
