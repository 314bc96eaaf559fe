G_LIM="max_forward=0.40"
gov() { # $1: extra limits fields, $2: extra top-level fields
  echo "dict(recover_trigger_momentum=True, recover_min_lead=0.10, swing_block_no_later=True, recover_capture_omega=0.8, limits=replace(P.limits,max_forward=0.40$1), timing=replace(P.timing, ss_time=0.65), slope_limit_phase=0.3, slope_ss_time=0.70$2)"
}
gov2 () 
{ 
    echo "dict(recover_trigger_momentum=True, recover_min_lead=0.10, swing_block_no_later=True, recover_capture_omega=0.8, limits=replace(P.limits,max_forward=0.40$1), timing=replace(P.timing, ss_time=0.65$3), slope_limit_phase=0.3, slope_ss_time=0.70$2)"
}
