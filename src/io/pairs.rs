//! Control-point pairs CSV (`id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z[,weight]`).
