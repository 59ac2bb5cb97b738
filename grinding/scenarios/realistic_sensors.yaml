# The paper's scenario with the F/T sensor, radars and encoders of real parts.
#
# Every field but the sensors keeps the paper's default; paper.yaml keeps the noiseless
# sensors.
#
# Frames: the F/T reading is [torque (N m); force (N)] in the sensor frame S, whose x is the
# disc axis (the thrust), so S's x is the transducer's z (Fz, Tz) and S's y, z its x, y.
sensors:
  force_torque:
    # ATI Industrial Automation Mini45, calibration SI-580-20 (ATI's Mini45 page, "Metric
    # calibrations (SI)", 16-bit DAQ / Net F/T / EtherCAT systems): ranges Fx, Fy 580 N,
    # Fz 1160 N, Tx, Ty, Tz 20 N m; resolution Fx, Fy, Fz 1/4 N, Tx, Ty 1/188 N m,
    # Tz 1/376 N m, quoted as the typical "effective resolution after dropping four counts of
    # noise". Chosen for its ranges: the 5 kg grinder's weight 0.117 m from the sensor loads
    # Tx/Ty with 5.7 N m, the disc's stall torque loads Tz with up to 8 N m (eq. 24's cap)
    # plus impacts, the force limit is 135 N.
    # resolution: the quoted step, per component in S (Tz, Tx, Ty; Fz, Fx, Fy).
    resolution: [0.00265957, 0.00531915, 0.00531915, 0.25, 0.25, 0.25]
    # noise_std: ATI gives no standard deviation; the quoted step is four raw counts of
    # noise dropped, so the raw noise spans about one step: taken as +-2 sigma, sigma =
    # step / 4, per sample. ATI states no bandwidth for the figure, so it is taken at this
    # sensor's sample rate (1 kHz), unfiltered (the controller's NormalForceEstimator and,
    # for the wrist's moments, its 50 Hz WrenchFilter, are what filters it).
    noise_std: [0.00066489, 0.00132979, 0.00132979, 0.0625, 0.0625, 0.0625]
    # bias: ATI publishes no offset drift; the controller tares the sensor in free space
    # before each approach (grinding.systems.safety.ft_tare, controller.ft_tare_s), so a bias
    # here would be tared away; none is set (faults.ft_bias injects one as a fault, which
    # appears after the tare).
    bias: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    sample_period: 0.001
  radars:
    # Acconeer A121 (60 GHz pulsed coherent 1D radar, XM125 module), at the scenario's
    # 100 Hz and 1 m. NOT FROM A DATA SHEET: no per-sample distance noise or accuracy figure
    # of the A121 could be read here (its data sheet was not reachable; Acconeer's own
    # documentation defines the accuracy metrics, docs/figure_of_merits/a121.rst of
    # acconeer-python-exploration, without values). 1 mm is a plausible figure,
    # kept until the data sheet's is entered. Acconeer's distance detector documentation
    # notes that ranges under ~6 cm (the 50 mm set-back at contact) need its close-range
    # leakage calibration.
    # The 1D range sensors whose figures could be reached do not fit this tool:
    # - TR-Electronic LLB500-00100 laser distance sensor (its manual, TR-ELE-BA-DGB-0022-04,
    #   4.1 "Measuring accuracy"): typical accuracy +-1 mm at 95.4 % (2 sigma: sigma 0.5 mm)
    #   in tracking mode; a long-range (500 m) device, not for a 50 mm stand-off.
    # - ST VL53L1X time-of-flight laser (ST's STEBCN2V1 user manual): short-distance mode to
    #   1.3 m, minimum ranging distance 40 mm, up to 50 Hz; "ranging error typically
    #   +-20 mm in the dark" (accuracy plus repeatability): twenty times this figure.
    noise_std: 0.001
    sample_period: 0.01
    max_range: 1.0
  encoders:
    # RLS AksIM-2 absolute rotary encoder, 20-bit resolution option (17-20 bit variants):
    # one count is 2 pi / 2^20 = 5.992e-6 rad.
    position_resolution: 5.992e-6
    # The drive differences positions at the 1 kHz servo rate: two independent rounding
    # errors (each uniform, variance q^2 / 12) over h = 1 ms give sigma_v = q / (sqrt(6) h)
    # = 5.992e-6 / 2.449e-3 = 2.446e-3 rad/s. The encoder's accuracy (a slowly varying
    # error over the turn) is not modelled: over the task's few degrees of travel it is
    # nearly constant and the arm's kinematic calibration takes it out.
    velocity_noise_std: 2.446e-3
