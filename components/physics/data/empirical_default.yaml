# ipt empirical misalignment model: eq. 15 z(r) = a0 + a1 cos(w r + b1) + a2 cos(2 w r + b2)
# per distal plane; current in A, voltage in V, phases in rad, w in rad/m, rmse = fit residual.
# Beyond fit_lateral_max_m: a quadratic taper to far_field when given, else the edge value held;
# between planes, cubic in h;
# outside the planes, the nearest plane. See components/physics/include/ipt/model/empirical_model.hpp
format: ipt-empirical-model/1
fit_lateral_max_m: 0.3
source: fitted from sweeps_fit.csv (default plant, seed 1, 5 repeats; far tail seed 3)
planes:
  - distal_m: 0.16
    repeats: 5
    current: {a0: 0.4571300271, a1: 0.3626147145, b1: 0.196482269, a2: 0.06695517393, b2: -1.895962927, w_rad_m: 9.609076612, rmse: 0.003878879205}
    voltage: {a0: 24.06107485, a1: 18.3966736, b1: 0.7882801768, a2: 6.910118246, b2: -1.980828602, w_rad_m: 7.191219658, rmse: 0.1371451491}
  - distal_m: 0.18
    repeats: 5
    current: {a0: 0.2307181881, a1: 0.2183507498, b1: 0.0877582412, a2: 0.04053765643, b2: -0.4536860877, w_rad_m: 8.827239584, rmse: 0.001562051096}
    voltage: {a0: 19.51855942, a1: 17.9286264, b1: 0.4370924371, a2: 3.8595306, b2: -1.322752262, w_rad_m: 6.828487837, rmse: 0.1371175721}
  - distal_m: 0.2
    repeats: 5
    current: {a0: 0.1525565833, a1: 0.1578480115, b1: -0.009609983603, a2: 0.03735360864, b2: -0.09083112591, w_rad_m: 8.442447531, rmse: 0.001451189934}
    voltage: {a0: 16.74083817, a1: 17.29335201, b1: 0.05159027869, a2: 0.5043190836, b2: -1.876451306, w_rad_m: 8.242720233, rmse: 0.1362765406}
  - distal_m: 0.22
    repeats: 5
    current: {a0: 0.134426344, a1: 0.1181422544, b1: 0.01278482114, a2: 0.01582012507, b2: -0.08748006474, w_rad_m: 9.329622812, rmse: 0.001292446854}
    voltage: {a0: 14.96305987, a1: 14.96470775, b1: -0.00114860769, a2: 0.1516581058, b2: 2.946182823, w_rad_m: 8.531389628, rmse: 0.143747453}
  - distal_m: 0.24
    repeats: 5
    current: {a0: 0.07580969416, a1: 0.1012522588, b1: -0.2366456855, a2: 0.03570560141, b2: 0.2413962323, w_rad_m: 7.339175033, rmse: 0.001281416196}
    voltage: {a0: 7.427704994, a1: 13.32021526, b1: -0.03873790497, a2: 4.876753777, b2: -0.01046910987, w_rad_m: 5.365854187, rmse: 0.133804076}
  - distal_m: 0.26
    repeats: 5
    current: {a0: -0.1985831889, a1: 0.4178516351, b1: -0.7723313397, a2: 0.1517056236, b2: 1.134097028, w_rad_m: 4.568781059, rmse: 0.001322284752}
    voltage: {a0: 9.705589115, a1: 11.21968535, b1: 0.1479270484, a2: 1.444011724, b2: -0.5178251457, w_rad_m: 6.530905032, rmse: 0.135455826}
  - distal_m: 0.28
    repeats: 5
    current: {a0: 0.07111889562, a1: 0.05194407507, b1: -0.05950602598, a2: 0.009209368666, b2: 0.09491456588, w_rad_m: 8.481799624, rmse: 0.001373569142}
    voltage: {a0: 9.486615411, a1: 9.360962355, b1: -0.001981975394, a2: 0.04199662521, b2: 1.222912947, w_rad_m: 8.06813302, rmse: 0.1246890909}
  - distal_m: 0.3
    repeats: 5
    current: {a0: 0.06085118029, a1: 0.03980691255, b1: -0.0807576016, a2: 0.006995137304, b2: 0.1217736434, w_rad_m: 8.353480216, rmse: 0.001375924091}
    voltage: {a0: 5.597680062, a1: 9.393184904, b1: -0.04852157108, a2: 1.152401629, b2: 0.08871992533, w_rad_m: 6.264347164, rmse: 0.1380583561}
far_field: {current_a: 0.03002531694, voltage_v: 0.1250458871}
